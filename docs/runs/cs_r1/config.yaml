# session 27: the recipe at 512 wide (cs_w512's settings) with the paper's risk level alpha = 1
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_r1
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  risk_level: 1.0
