# session 25: the recipe from scratch with a wall harness: (800, 80) past 6° of tilt, each
# step past it a training tilt cost of 1
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd2
num_threads: 1
seed: 0
task:
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
