# session 36: a command curriculum from scratch (cs_lkc's critic settings, shipped stand pose):
# training commands scaled from 0.25 of Cassie's ranges to all of them over 192 k steps
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_cur
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
task:
  command_curriculum_steps: 192000
  command_curriculum_start: 0.25
