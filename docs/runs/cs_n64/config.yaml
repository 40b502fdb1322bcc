# session 28: the recipe at 512 wide with a 4x larger fleet (64 robots; the update ratio,
# batch and latest steps unchanged): the latest 1000 steps come from 64 robots, not 16
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_n64
num_threads: 1
num_envs: 64
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
