# session 41: cs_rbw7 judged on fifteen confirm seeds (320 episodes per judgement with the
# evaluation seed): the shipped policy falls in about 0.5 % of its episodes, and 80-160
# episodes pass such an actor half the time or more
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbw15
num_threads: 1
seed: 3
init_from: runs/_snap/cs_rbx_144k.safetensors
eval_every: 8000
confirm_seeds: [12346, 12347, 12348, 12349, 12350, 12351, 12352, 12353, 12354, 12355, 12356, 12357, 12358, 12359, 12360]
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
