# session 33: branch of cs_lkc at its 192 k best checkpoint (the shipped policy, with its fitted
# critics and replay) with the noise capped lower, sigma <= e^-4.7 (cs_lkc sat at e^-4.35)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lkb
num_threads: 1
seed: 0
init_from: runs/cs_lkc/best_checkpoint.safetensors
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  init_log_std: -4.7
  log_std_max: -4.7
