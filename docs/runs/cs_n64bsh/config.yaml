# session 28: cs_n64b (64 robots, update every 4000 steps on a 16,000-sample batch) from the
# shipped policy with fresh critics (4 critic-only updates = 16 k steps)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_n64bsh
num_threads: 1
num_envs: 64
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 4
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  update_every: 4000
  batch_size: 16000
  latest_steps: 4000
