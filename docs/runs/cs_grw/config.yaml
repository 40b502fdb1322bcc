# cs_sh45 (shipped policy, fresh critics, σ e^-4.5) + graded tilt surrogate from 2° (ramp 13°):
# the constraint binds on the live states' everyday lean, not only on falls
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_grw
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
task:
  tilt_cost_ramp_deg: 13.0
