# session 37: control of the update-frequency test: cs_lkc's recipe from the shipped policy
# (fresh critics, 16 warm-up critic updates), one policy update per 1000 env steps
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_u1k
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
