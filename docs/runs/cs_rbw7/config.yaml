# session 41: cs_rbh (cs_rbx's 144 k checkpoint, actor of 120 k = the shipped policy, half
# the trust region) judged on seven confirm seeds instead of three, with rollback_backtrack 2:
# cs_rbh's 208 k actor, kept on four seeds, fell on held-out seed 1
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbw7
num_threads: 1
seed: 2
init_from: runs/_snap/cs_rbx_144k.safetensors
eval_every: 8000
confirm_seeds: [12346, 12347, 12348, 12349, 12350, 12351, 12352]
rollback_unsafe: true
rollback_margin: 0.01
rollback_backtrack: 2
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
