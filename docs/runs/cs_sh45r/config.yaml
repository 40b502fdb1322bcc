base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_sh45r
num_threads: 1
seed: 0
critic_warmup_updates: 16
log_std_max_schedule: {96000: -5.0}
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
