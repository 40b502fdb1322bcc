# session 42: cs_rbw7 (cs_rbx's 144 k checkpoint, actor = the shipped policy, eps 0.0005, seven
# confirm seeds, backtrack 2) plus rollback_noise_falls 1: a kept actor, run with its own noise
# on the same eight seeds, may fall in at most one episode more than the last safe actor
# (152-184 k were judged by a first version that reused the same noise draws and the anchor count
# of its evaluation; resumed at 184 k with fresh draws and the anchor re-measured each time)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbn
num_threads: 1
seed: 2
init_from: runs/_snap/cs_rbx_144k.safetensors
eval_every: 8000
confirm_seeds: [12346, 12347, 12348, 12349, 12350, 12351, 12352]
rollback_unsafe: true
rollback_margin: 0.01
rollback_backtrack: 2
rollback_noise_falls: 1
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
