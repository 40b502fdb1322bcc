# session 34: cs_lkc's settings from scratch on a crouched Cassie (base 0.98 m instead of 1.007,
# CoM over the sole centre; leg 4.0 cm short of full extension instead of 1.4 cm). Open loop
# on the recipe's reference it falls 11 % at sigma 0.025 (stand pose 41 %)
base: /work/main/config/train_cassie.yaml
robot: docs/runs/cs_h98/cassie_h98.yaml
run_dir: runs/cs_h98
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
