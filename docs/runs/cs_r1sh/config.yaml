# session 27: the paper's risk level for locomotion (alpha = 1, Table 4) instead of the recipe's 0.5,
# from the shipped policy with fresh critics: at alpha = 0.5 the tilt constraint's F sits far above
# d whenever any robot of the fleet falls, so 90+ % of the updates are recovery steps and the
# reward stops acting after the first ~100 k steps
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_r1sh
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  risk_level: 1.0
