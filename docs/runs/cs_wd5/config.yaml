# session 25: cs_wd1 (shipped policy + wall harness past 6°, σ e^-4.5) with a dense graded tilt
# cost in training: C1' = θ/15° below the wall (tilt_cost_ramp_deg 15), 1 past it, limit 0.2
# per step (the shipped policy: 0.13). The reward critic's action gradient is informative and
# the indicator tilt critic's is not (session 25 probe), so give the tilt critic a dense signal.
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd5
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
  cost_limits: [0.2, 0.025, 0.4]
task:
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
  tilt_cost_ramp_deg: 15.0
