# session 29: the Cassie recipe (512-wide) from scratch with sdac.reach_fraction 0.5
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rf5s
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  reach_fraction: 0.5
