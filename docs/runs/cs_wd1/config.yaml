# session 25: the shipped policy (cs_sh45's branch: fresh critics, σ e^-4.5) with a wall
# harness: (800, 80) past 6° of tilt, each step past it a training tilt cost of 1
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd1
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
task:
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
