# session 24: from scratch, stride g = 1 + harness k_p 800, k_d 80 removed over 400 k steps,
# σ e^-3 (4.5x the recipe's) lowered to e^-4.5 as the harness goes
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_as4
num_threads: 1
seed: 0
log_std_max_schedule: {200000: -3.5, 300000: -4.0, 400000: -4.5}
sdac:
  init_log_std: -3.0
  log_std_max: -3.0
task:
  stride_gain: 1.0
  assist_gains: [800.0, 80.0]
  assist_anneal_steps: 400000
