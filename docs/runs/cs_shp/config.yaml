# cs_sh45 (shipped policy, 512-wide, fresh critics, sigma e^-4.5) + 2 cm lift + swing-leg placement term
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_shp
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
