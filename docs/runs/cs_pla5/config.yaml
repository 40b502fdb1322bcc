# as cs_pla, 512-wide networks
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_pla5
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
