# session 26: cs_wd11 at 248 k (stride g 0.5 under the capped wall; its walled fleet reached the
# tilt limit but the evaluations without the wall fell in 5-20 %) with a 5x tighter training
# tilt limit: the wall's cost undercharges a caught fall, so hold the walled fleet lower
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd12
init_from: runs/cs_wd11
num_threads: 1
seed: 0
critic_warmup_updates: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -3.0
  log_std_max: -3.0
  cost_limits: [0.005, 0.025, 0.4]
task:
  stride_gain: 0.5
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
  assist_torque_max: 600.0
