# cs_plgd in its falling phase (~300 k, recovery steps every update) with a 10x trust region
# (eps 0.02): do larger recovery steps bring the fleet falls down?
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_plgde
num_threads: 1
seed: 0
sdac:
  cost_limits: [0.005, 0.025, 0.4]
  policy_frozen: drop
  trust_region_eps: 0.02
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
  tilt_cost_ramp_deg: 10.0
