# session 41: cs_rbx branched at 200 k (actor of 152 k after six rollbacks in a row) with
# rollback_backtrack 3: an unsafe actor is cut back to 1/2, 1/4, 1/8 of its way from the
# last safe one before it is thrown away
# (its CSVs lack cs_rbx's rows 152-200 k, which are in docs/runs/cs_rbx: the branch copied the
# logs lying next to the snapshot, which were of 144 k)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbxb
num_threads: 1
seed: 0
init_from: runs/_snap/cs_rbx_208k.safetensors
rollback_backtrack: 3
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
