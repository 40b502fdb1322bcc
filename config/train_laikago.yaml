# Training recipe for Laikago: config/train.yaml with the settings below (fields here replace
# train.yaml's; `sdac` and `task` are merged key by key). Run: sdac-train --config
# config/train_laikago.yaml. Why each setting (records in docs/sessions/):
# - the kp-200 variant (config/robots/laikago_kp200.yaml, a documented deviation): at the
#   public kp 100 the robot sags and falls under a reference foot lift or small noise;
# - a 5 cm reference foot lift: it trots in place within every limit open loop;
# - a levelling term in the reference (task.attitude_gains, a deviation from the paper's
#   task, session 9): the trot is an inverted pendulum over the support diagonal and rolls
#   over under exploration noise (90 % of episodes at sigma = 0.02 without it); with these
#   gains the open-loop trot survives sigma = 0.05 (6 % falls), so the policy can explore at
#   sigma = e^-3.5 (capped at e^-3) instead of the e^-5 the old recipe needed, and its mean
#   moves ~4x further per update (the KL trust region bounds it by about sigma*sqrt(2 eps));
# - left/right mirroring (task.mirror, as in the public code): one network for both halves
#   of the trot;
# - trust region eps = 0.002 (train.yaml's), alpha = 0.5, no uniform random start, zero
#   policy head (the first episodes run the reference exactly).
# The shipped interim policy (policies/laikago_kp200.md) came from this recipe, seed 0, to
# 568 k steps (run lk_att), then branches with sigma capped lower (fewer falls of the
# training fleet once it walks): sdac-train --config config/train_laikago.yaml --run-dir
# runs/lk_att_s4 --init-from runs/lk_att --sdac init_log_std=-4.0 --sdac log_std_max=-4.0
# to 840 k, then the same from runs/lk_att_s4 with -4.5 (run lk_att_s45) to 1,152 k.
# Seed 1 of this recipe fell in 25-30 % of its training episodes from 50 k steps and stood
# (RMS 1.12 at 0.3 M), so the recipe is not yet robust to the seed.
base: train.yaml
robot: laikago_kp200
run_dir: runs/laikago
total_steps: 8000000
eval_every: 24000
sdac:
  init_log_std: -3.5
  log_std_max: -3.0
  risk_level: 0.5
  actor_head_gain: 0.0
  random_start_steps: 0
task:
  use_trajectory_generator: true
  foot_lift_height: 0.05
  mirror: true
  attitude_gains: [3.0, 0.3, 3.0, 0.3]
