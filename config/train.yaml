# Training run defaults (sdac-train and train_node read this file; every field is
# documented in sdac_ros/training/config.py:TrainConfig).
robot: mini_cheetah        # config/robots/<robot>.yaml
preset: fast               # SDAC hyperparameters: fast (this 2-core machine) | paper
sdac:                      # per-field overrides of the preset (see config/sdac.yaml)
  # Update schedule (session 3, docs/sessions/2026-12-14-session3.md): an update every
  # 1,000 env steps (the paper's rate) on the latest 1,000 + 3,000 replayed samples, critics
  # trained with 5 epochs of 1,000-sample minibatches (20 Adam steps, a quarter of the
  # arithmetic of 20 full-batch epochs), trust region eps = 0.002. Per hour this machine
  # makes ~4x as many policy steps as the session-2 default (20 full-batch epochs every
  # 2,000 steps), and from scratch it reached RMS v_x 0.72 in 28 min instead of 0.81 in 55.
  critic_epochs: 5
  critic_minibatch: 1000
  update_every: 1000
  latest_steps: 1000
  trust_region_eps: 0.002
task:                      # per-field overrides of TaskConfig (sdac_ros/task)
  use_trajectory_generator: true   # reference foot lift in phase with the gait clock
  foot_lift_height: 0.05           # m; off (false) reproduces the paper exactly
num_envs: 16               # robots in the in-process fleet
num_threads: 2             # MuJoCo rollout threads and torch threads
total_steps: 2000000       # environment steps
run_dir: runs/mini_cheetah # checkpoint.safetensors, progress.csv, eval.csv
seed: 0
device: auto               # auto | cpu | cuda
eval_every: 100000         # env steps between evaluations (20 episodes × 500 steps)
eval_episodes: 20
keep_candidates: 5         # policies of the 5 best safe evaluations -> run_dir/candidates/
keep_best_checkpoint: true # full checkpoint at each new best policy -> run_dir/best_checkpoint.safetensors
checkpoint_every: 1        # episode rounds between checkpoints
resume: true               # continue from run_dir/checkpoint.safetensors if present
log_std_max_schedule: {}   # {env step: L}: the actor's log-std cap is L from that step on
collector: local           # local (in-process fleet) | topic (/sdac/transitions)
tensorboard: false
