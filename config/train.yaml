# Training run defaults (sdac-train and train_node read this file; every field is
# documented in sdac_ros/training/config.py:TrainConfig).
robot: mini_cheetah        # config/robots/<robot>.yaml
preset: fast               # SDAC hyperparameters: fast (this 2-core machine) | paper
sdac:                      # per-field overrides of the preset (see config/sdac.yaml)
  critic_epochs: 20        # 4x the fast preset: cost critics lag the policy less (docs/sessions)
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
checkpoint_every: 1        # episode rounds between checkpoints
resume: true               # continue from run_dir/checkpoint.safetensors if present
collector: local           # local (in-process fleet) | topic (/sdac/transitions)
tensorboard: false
