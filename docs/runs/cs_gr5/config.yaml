# cs_gr at 72 k (shipped policy + graded tilt surrogate, ramp 10°) with a 5x tighter training
# limit on the graded tilt cost (evaluation keeps eq. 20 and 0.025)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_gr5
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
  cost_limits: [0.005, 0.025, 0.4]
task:
  tilt_cost_ramp_deg: 10.0
