# cs_plg at 144 k (2 cm lift + placement + graded tilt), training tilt limit 0.005,
# policy step over the live states only (policy_frozen: drop)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_plgd
num_threads: 1
seed: 0
sdac:
  cost_limits: [0.005, 0.025, 0.4]
  policy_frozen: drop
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
  tilt_cost_ramp_deg: 10.0
