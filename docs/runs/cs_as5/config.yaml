# session 24: cs_as4's policy at 256 k steps (it walked +0.87 m/s at +1 with the harness at
# s = 0.38, fell without it; runs/cs_as4_256k.safetensors, --init-policy) with fresh critics
# and the gated harness schedule: s drops by 0.08 per round while at most 5 % of the fleet's
# episodes fall, rises by 0.08 otherwise
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_as5
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  init_log_std: -3.5
  log_std_max: -3.5
task:
  stride_gain: 1.0
  assist_gains: [800.0, 80.0]
  assist_anneal_steps: 100000
  assist_fall_target: 0.05
