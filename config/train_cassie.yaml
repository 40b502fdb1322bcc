# Training recipe for Cassie: config/train.yaml with the settings below (fields here replace
# train.yaml's; `sdac` and `task` are merged key by key). Run: sdac-train --config
# config/train_cassie.yaml. Why each setting (records in docs/sessions/):
# - Cassie survives only tiny joint-target noise open loop, so σ is capped at e^-5.3
#   (bench/probe_gait.py on the 1 cm foot lift: 8 robots at σ = 0.005 → no fall, σ = 0.01
#   → half fall; session 8 with 16 robots: 25 % fall at 0.005, 31 % at 0.01, 56 % at 0.02:
#   even this cap leaves the policy to learn balance from the start);
# - a 1 cm reference foot lift steps in place within every limit (contact timing 0.23 < 0.4,
#   no fall), where the standing pose violates contact timing (0.50) and ≥ 2 cm lifts fall;
# - no uniform random start and a zero policy head: the first episodes run that reference
#   exactly, so the cost critics do not start from a replay full of falls;
# - α = 0.5: the constraint on the upper half of the cost distribution (session 5: the
#   risk-averse constraint kept Laikago inside its limits where α = 1 did not).
base: train.yaml
robot: cassie
run_dir: runs/cassie
total_steps: 6000000
eval_every: 24000
sdac:
  init_log_std: -5.3
  log_std_max: -5.3
  risk_level: 0.5
  actor_head_gain: 0.0
  random_start_steps: 0
task:
  use_trajectory_generator: true
  foot_lift_height: 0.01
