# session 32: cs_lkc settings from scratch on Cassie with kp x2; sigma scaled by 1/2 (same torque noise as the recipe)
base: /work/main/config/train_cassie.yaml
robot: docs/runs/cs_kp2s/cassie_kp2x.yaml
run_dir: runs/cs_kp2s
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  init_log_std: -5.2
  log_std_max: -4.7
