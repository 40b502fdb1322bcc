# cs_pla (2 cm lift + placement term, 256-wide, from scratch) + graded tilt surrogate (ramp 10°)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_plg
num_threads: 1
seed: 0
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
  tilt_cost_ramp_deg: 10.0
