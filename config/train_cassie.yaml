# Training recipe for Cassie: config/train.yaml with the settings below (fields here replace
# train.yaml's; `sdac` and `task` are merged key by key). Run: sdac-train --config
# config/train_cassie.yaml. Why each setting (records in docs/sessions/):
# - an ankle term in the reference (task.ankle_gains, a deviation from the paper's task,
#   session 10): without it Cassie's open-loop stepping falls forwards or backwards under
#   tiny joint-target noise (16 robots x 4 seeds on the 1 cm lift: 58 % at σ = 0.02; session
#   8: 25 % even at σ = 0.005), the pelvis pitching past what the 45 N m toe motors hold;
#   the soles pitched by -0.3·θ + 0.2 s·ω_y (the rate term is the ankle strategy: toes press
#   down while the base pitches forwards) bring that to 9 % at σ = 0.02 and 3 % at 0.015,
#   so σ starts at e^-4.5 (0.011) capped at e^-4 (0.018) instead of the e^-5.3 cap the
#   policy needed before;
# - left/right mirroring (task.mirror, as in the public code): one network for both legs;
# - a 1 cm reference foot lift steps in place within every limit (contact timing 0.23 < 0.4,
#   no fall), where the standing pose violates contact timing (0.50) and ≥ 2 cm lifts fall;
# - no uniform random start and a zero policy head: the first episodes run that reference
#   exactly, so the cost critics do not start from a replay full of falls;
# - α = 0.5: the constraint on the upper half of the cost distribution (session 5: the
#   risk-averse constraint kept Laikago inside its limits where α = 1 did not).
# - three held-out confirmation seeds (confirm_seeds; session 19): a Cassie policy that is
#   safe on two seeds still falls on others (session 18's 512-wide 288 k policy: 0.393 on
#   the evaluation seed, falls on three held-out seeds), so best_policy must pass three.
base: train.yaml
robot: cassie
run_dir: runs/cassie
total_steps: 6000000
eval_every: 24000
confirm_seeds: [12346, 12347, 12348]
sdac:
  init_log_std: -4.5
  log_std_max: -4.0
  risk_level: 0.5
  actor_head_gain: 0.0
  random_start_steps: 0
task:
  use_trajectory_generator: true
  foot_lift_height: 0.01
  mirror: true
  ankle_gains: [-0.3, 0.2]
