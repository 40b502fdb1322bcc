# session 37: explorers and a larger trust region: cs_ex4 (4 of 16 robots at sigma x e, from
# the shipped policy) with trust_region_eps 0.016 (8x the recipe's KL, 2.8x the mean's step)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_x4e16
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
explorers: 4
explorer_log_std_offset: 1.0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  trust_region_eps: 0.016
