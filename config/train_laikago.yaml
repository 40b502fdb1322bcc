# Training recipe for Laikago: config/train.yaml with the settings below (fields here replace
# train.yaml's; `sdac` and `task` are merged key by key). Run: sdac-train --config
# config/train_laikago.yaml. Why each setting (records in docs/sessions/):
# - the kp-200 variant (config/robots/laikago_kp200.yaml, a documented deviation): at the
#   public kp 100 the robot sags and falls under a reference foot lift or small noise;
# - a 5 cm reference foot lift: it trots in place within every limit open loop;
# - σ capped at e^-5: at e^-4.5 the training fleet fell in 6-30 % of its episodes, so 90 %
#   of the updates were recovery steps and the policy stood still (RMS v_x ≈ 0.95);
# - trust region ε = 0.002 (train.yaml's): the mean moves by at most σ·sqrt(2ε) per update,
#   so σ = e^-5 learns slowly, but 10× that ε made the policy walk into falls (run lk_s5e,
#   session 7); the shipped policy's runs (lk_r05 → lk_s5) used 0.002;
# - α = 0.5, no uniform random start, zero policy head (as for Cassie).
base: train.yaml
robot: laikago_kp200
run_dir: runs/laikago
total_steps: 8000000
eval_every: 24000
sdac:
  init_log_std: -5.0
  log_std_max: -5.0
  risk_level: 0.5
  actor_head_gain: 0.0
  random_start_steps: 0
task:
  use_trajectory_generator: true
  foot_lift_height: 0.05
