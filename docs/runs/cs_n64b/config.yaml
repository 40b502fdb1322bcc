# session 28: the recipe at 512 wide with a 4x larger fleet and 4x larger updates
# (update every 4000 steps on a 16,000-sample batch with the latest 4000 steps): the same
# arithmetic per environment step, a quarter of the policy steps, each on 4x the data
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_n64b
num_threads: 1
num_envs: 64
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  update_every: 4000
  batch_size: 16000
  latest_steps: 4000
