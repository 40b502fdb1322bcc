# session 38: Cassie from scratch (config/train_cassie.yaml's reference start) with
# layer-normed critics and cs_lkc's critic settings; left running at the session's end
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lnfs
num_threads: 2
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
