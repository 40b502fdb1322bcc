# session 24: cs_as4 with the gated harness schedule (s -0.02 per round while at most 5 % of
# the fleet's episodes fall, +0.02 otherwise): from scratch, σ e^-3 lowered to e^-4.5
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_as6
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
  assist_fall_target: 0.05
