# session 37: the update-frequency test: as cs_u1k but a policy update every 250 env steps
# (4x the trust-region steps per env step) with critic epochs 5 (the same critic passes per
# env step); warm-up 64 critic updates (the same 16 k env steps)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_u250
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 64
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 5
  latest_steps: 3000
  update_every: 250
  policy_frozen: drop
