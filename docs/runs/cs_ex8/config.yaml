# session 37: wider-noise explorers: cs_u1k (cs_lkc's recipe from the shipped policy) with
# 8 of the 16 training robots acting with sigma x 1.65 (explorer_log_std_offset 0.5)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_ex8
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
explorers: 8
explorer_log_std_offset: 0.5
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
