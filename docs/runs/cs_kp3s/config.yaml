# session 33: cs_lkc settings from scratch on Cassie with kp x3; sigma e^-5..e^-4.5 (about 1.8x the recipe's torque noise; open loop kp x3 stands 3x)
base: /work/main/config/train_cassie.yaml
robot: docs/runs/cs_kp3s/cassie_kp3x.yaml
run_dir: runs/cs_kp3s
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  init_log_std: -5.0
  log_std_max: -4.5
