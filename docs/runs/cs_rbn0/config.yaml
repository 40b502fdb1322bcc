# session 42 (left running): cs_rbn's 288 k checkpoint, seed 3, rollback_noise_falls 0
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbn0
num_threads: 1
seed: 3
init_from: runs/_snap/cs_rbn_288k.safetensors
eval_every: 8000
confirm_seeds: [12346, 12347, 12348, 12349, 12350, 12351, 12352]
rollback_unsafe: true
rollback_margin: 0.01
rollback_backtrack: 2
rollback_noise_falls: 0
explorers: 4
explorer_log_std_offset: 1.0
explorer_states: drop
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
  trust_region_eps: 0.0005
