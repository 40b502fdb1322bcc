# Cassie recipe + 2 cm lift + swing-leg placement term (task.placement_gains)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_pla
num_threads: 1
seed: 0
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
