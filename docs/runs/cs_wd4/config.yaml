# session 25: cs_wd1 (shipped policy + wall harness past 6°) with σ e^-3.0: the wall keeps the
# fleet up under 4.5x the noise, so the cost critics see more action variation
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd4
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -3.0
  log_std_max: -3.0
task:
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
  assist_torque_max: 600.0
# session 26: resumed at 400 k with the harness capped at 300 N m (to 416 k), then at 600 N m
