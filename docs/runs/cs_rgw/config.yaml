# the Cassie recipe from scratch (256-wide) + graded tilt surrogate from 2° (ramp 13°)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rgw
num_threads: 1
seed: 0
task:
  tilt_cost_ramp_deg: 13.0
