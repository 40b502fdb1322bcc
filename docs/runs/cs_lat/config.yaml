# experiment: Cassie recipe + 2 cm lift + swing-leg placement term (/tmp/lat/patch.py, outside the project)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lat
num_threads: 1
seed: 0
task:
  foot_lift_height: 0.02
