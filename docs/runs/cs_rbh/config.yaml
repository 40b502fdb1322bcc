# session 41: a branch of cs_rbx at 144 k (actor of 120 k, critics of 144 k) with half the
# trust region (eps 0.0005) and seed 1: smaller actor moves between two evaluations, so that
# rollback_margin can keep a safe improvement where cs_rbx's 8-update branches overshot
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbh
num_threads: 1
seed: 1
init_from: runs/_snap/cs_rbx_144k.safetensors
eval_every: 8000
rollback_unsafe: true
rollback_margin: 0.01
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
