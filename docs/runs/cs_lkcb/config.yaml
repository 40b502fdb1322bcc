# session 30: cs_lkc branched at its 192 k checkpoint (the shipped policy) with sigma capped at
# e^-4.5 (as the session-19 branch cs_w5b1 was)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lkcb
num_threads: 1
seed: 0
init_from: runs/forks/lkc_192.safetensors
critic_warmup_updates: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  log_std_max: -4.5
