# cs_sh45 (shipped policy, fresh critics, σ e^-4.5) + graded tilt surrogate (ramp 10°: 5°→15°)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_gr
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
task:
  tilt_cost_ramp_deg: 10.0
