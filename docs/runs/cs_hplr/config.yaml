# session 42: the crouch h98 with the placement term (cs_hpl of session 35, the fastest
# from-scratch learner: 0.372 at 96 k, but falling) from scratch, now under the rollback
# machinery of sessions 40-41 (rollback_unsafe, margin 0.01, backtrack 2, four explorers at
# sigma*e with their states dropped, layer-normed critics), judged on seed 12345 + 3 confirm seeds
base: /work/main/config/train_cassie.yaml
robot: docs/runs/cs_h98/cassie_h98.yaml
run_dir: runs/cs_hplr
num_threads: 1
seed: 0
eval_every: 8000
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
task:
  placement_gains: [-1.0, 0.3, 1.0]
