# session 26: the shipped policy with a command-driven stride in the reference (g 1.0) under
# the capped wall and σ e^-3: open loop (probe_policy) the stride alone makes every robot fall,
# with the wall none falls but the median tilt is 6.6° (g 1). Does SDAC, held to the tilt limit
# by the wall's cost, learn a faster gait on the striding reference?
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd10
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -3.0
  log_std_max: -3.0
task:
  stride_gain: 1.0
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
  assist_torque_max: 600.0
