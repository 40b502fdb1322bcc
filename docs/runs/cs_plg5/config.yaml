# cs_plg at 144 k (2 cm lift + placement + graded tilt surrogate, 256-wide) with a 5x tighter
# training limit on the graded tilt cost (evaluation keeps eq. 20 and 0.025)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_plg5
num_threads: 1
seed: 0
sdac:
  cost_limits: [0.005, 0.025, 0.4]
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
  tilt_cost_ramp_deg: 10.0
