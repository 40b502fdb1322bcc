# session 40: cs_rbw (rollback_unsafe with rollback_margin 0.01 from the shipped policy) with
# cs_ex4dn's explorers (4 robots at sigma*e, their states out of the policy step), so the
# critics see wider actions around the pinned actor and learn its action gradients
# (init_policy was then session 30's policy, cs_lkc 192 k: policies/cassie.safetensors before
# session 40 shipped this run's 120 k actor)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbx
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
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
