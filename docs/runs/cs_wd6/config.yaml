# session 25: cs_wd4 (shipped policy, σ e^-3, wall harness past 6°) with the policy step on
# 10,000 states of the newest 8,000 replay steps: the probe found the recovery step's action
# change aligned with the tilt critic's descent direction at cosine 0.37 there, 0.08 on the
# public code's segment batch
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd6
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -3.0
  log_std_max: -3.0
  policy_states: 10000
  policy_window: 8000
task:
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
