# session 36: a gated command curriculum on the crouch h98 with the placement term (cs_hpl of
# session 35: the sturdiest open-loop reference so far), cs_lkc's critic settings, from scratch:
# training commands scaled from 0.25 of Cassie's ranges to all of them over at least 192 k
# steps, growing only after a round with at most one of the 16 robots falling
base: /work/main/config/train_cassie.yaml
robot: docs/runs/cs_h98/cassie_h98.yaml
run_dir: runs/cs_curh
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
task:
  placement_gains: [-1.0, 0.3, 1.0]
  command_curriculum_steps: 192000
  command_curriculum_start: 0.25
  command_curriculum_fall_target: 0.07
