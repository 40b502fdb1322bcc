# from cs_plgdz's checkpoint (cs_plgd's falling phase, ~370 k), cs_plgd's settings (eps 0.002);
# observation normaliser frozen (obs_norm_freeze_after 1)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_plgdf
num_threads: 1
seed: 0
sdac:
  cost_limits: [0.005, 0.025, 0.4]
  policy_frozen: drop
  obs_norm_freeze_after: 1
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
  tilt_cost_ramp_deg: 10.0
