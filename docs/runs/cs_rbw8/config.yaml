# session 40: a branch of cs_rbw (rollback_unsafe, rollback_margin 0.01) from its checkpoint at
# the time of branching, critics and replay included, judged on eight seeds instead of four:
# the evaluation seed and seven confirm seeds (12346-12352). Seeds 1-4 stay held out.
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbw8
init_from: runs/cs_rbw/checkpoint.safetensors
num_threads: 1
seed: 0
eval_every: 8000
confirm_seeds: [12346, 12347, 12348, 12349, 12350, 12351, 12352]
rollback_unsafe: true
rollback_margin: 0.01
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
