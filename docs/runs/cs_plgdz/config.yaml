# cs_plgd in its falling phase (~300 k, recovery steps every update) with a 20x smaller trust
# region (eps 0.0001): the policy all but stops; do the falls stay, fall or rise without the steps?
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_plgdz
num_threads: 1
seed: 0
sdac:
  cost_limits: [0.005, 0.025, 0.4]
  policy_frozen: drop
  trust_region_eps: 0.0001
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
  tilt_cost_ramp_deg: 10.0
