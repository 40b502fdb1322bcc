# cs_gr at 72 k (shipped policy + graded tilt surrogate, ramp 10°), training tilt limit 0.005,
# policy step over the live states only (policy_frozen: drop)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_grd
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
  cost_limits: [0.005, 0.025, 0.4]
  policy_frozen: drop
task:
  tilt_cost_ramp_deg: 10.0
