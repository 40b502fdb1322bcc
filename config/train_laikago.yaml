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
#   sigma = e^-3.5 (capped at e^-3) instead of e^-5;
# - left/right mirroring (task.mirror, as in the public code): one network for both halves
#   of the trot;
# - trust region eps = 0.002 (train.yaml's), alpha = 0.5, no uniform random start, zero
#   policy head (the first episodes run the reference exactly);
# - the policy step over the live states only (policy_frozen: drop, session 12): a fallen
#   robot's frozen states hold cost atoms near 1/(1 - gamma) that no step can change;
# - better-fitted cost critics (session 13): critic_epochs 20 and latest_steps 3000 (of
#   the 4000-step batch). With the fast preset's 5 epochs the tilt critic's mean at the live
#   states was 2.5-4.4x below the realized cost-to-go (bench/probe_cost_critic.py): the rare,
#   large fall costs are underfit, and F_k over the live states saw a third of the hazard.
# - exploration noise annealed (log_std_max_schedule, session 14): sigma capped at e^-4 from
#   408 k steps and e^-4.5 from 480 k. By 400 k the policy walks, and the noise it learned
#   under then topples it (48 robots at sigma e^-3: 19 % fell; at e^-4: none), so every
#   update was a recovery step and RMS v_x sat at 0.38-0.40; under the lower caps the
#   fleet keeps the limits, the updates are reward steps again, and it went 0.365 -> 0.271.
# The shipped policy (policies/laikago_kp200.md) is this recipe, seed 0, to 552 k steps (run
# lk_e20 from scratch to 408 k, then the branches lk_ls4 (cap e^-4) and lk_ls45 (cap e^-4.5)
# that the schedule names; RMS v_x 0.271), then a branch with eq. 20's power weight halved
# (session 15, a deviation from the paper's reward; 0.232 at 624 k):
#   sdac-train --config config/train_laikago.yaml --run-dir runs/lk_pw5
#     --init-from runs/lk_ls45/best_checkpoint.safetensors --task power_weight=0.0005
# This file keeps the paper's weight: the halved weight from scratch (session 16, runs
# lk_pw5_s0 / lk_pw5_s1) reached 0.267 at 552 k on seed 0 (held-out 0.270 / 0.197 / 0.256)
# and then 0.25-0.26 with evaluation falls, and 0.39-0.45 with falls on seed 1 to 600 k,
# where this recipe's seed 1 had 0.299 at 552 k. The previous recipe (5 critic
# epochs, latest 1000, policy_frozen act) needed three sigma-lowering branches to reach
# 0.450 at 1.15 M steps; its seed 1 fell from 50 k steps and stood. This recipe on seed 1, from
# scratch (run lk_sch_s1, session 14): 0.48 at 336-432 k, then under the schedule 0.299 at
# 552 k (held-out 0.366 / 0.221 / 0.321, every limit, no fall) and 0.285 at 624 k (session
# 15). Past ~550 k every run of this recipe sits at 0.28-0.34: the gait then runs about as
# fast as eq. 20's power term allows (bench/probe_tracking.py, session 15).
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
  policy_frozen: drop
  critic_epochs: 20
  latest_steps: 3000
task:
  use_trajectory_generator: true
  foot_lift_height: 0.05
  mirror: true
  attitude_gains: [3.0, 0.3, 3.0, 0.3]
log_std_max_schedule: {408000: -4.0, 480000: -4.5}
