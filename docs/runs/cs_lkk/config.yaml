# session 30: cs_lkc (Laikago's critic settings on Cassie, from the shipped policy) branched
# at its 64 k checkpoint with a 4x trust region (eps 0.004)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lkk
num_threads: 1
seed: 0
init_from: runs/forks/lkc_a.safetensors
critic_warmup_updates: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  trust_region_eps: 0.004
