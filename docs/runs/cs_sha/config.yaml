base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_sha
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -4.5
  log_std_max: -4.5
  n_atoms: 100
  n_target_atoms: 200
  cost_limits: [0.005, 0.005, 0.4]
