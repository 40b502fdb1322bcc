# train_node parameters (sdac_ros/nodes/train_node.py declares each with a description and
# range; the training fields are those of sdac_ros/training/config.py:TrainConfig).
/**:
  ros__parameters:
    # --- the training run (TrainConfig) ---
    robot: mini_cheetah          # config/robots/<robot>.yaml (or a path to a robot YAML)
    preset: fast                 # SDAC hyperparameters: fast | paper
    # SDACConfig overrides ('{batch_size: 2000}' or 'batch_size=2000'); the schedule of
    # config/train.yaml (update every 1000 steps, 5 x 1000-sample critic epochs, eps 0.002)
    sdac: '{critic_epochs: 5, critic_minibatch: 1000, update_every: 1000, latest_steps: 1000, trust_region_eps: 0.002}'
    task: '{use_trajectory_generator: true, foot_lift_height: 0.05}'  # TaskConfig overrides
                                 # (reference foot lift on for Mini-Cheetah; '{}' = paper)
    num_envs: 16                 # local: robots in the in-process fleet
    num_threads: 2               # MuJoCo rollout threads and torch threads
    total_steps: 2000000         # environment steps (all robots / actors)
    run_dir: ''                  # '' = runs/<robot>: checkpoint, progress.csv, eval.csv
    seed: 0
    device: auto                 # auto | cpu | cuda | cuda:<i>
    eval_every: 100000           # local: env steps between evaluations (0 = never)
    eval_episodes: 20
    keep_candidates: 5           # policies of the 5 best safe evaluations in run_dir/candidates
    keep_best_checkpoint: true   # full checkpoint at each new best policy -> run_dir/best_checkpoint.safetensors
    confirm_seeds: [12346]       # local: held-out seeds a new best policy must also pass
    checkpoint_every: 1          # local: episode rounds; topic: updates between checkpoints
    resume: true                 # continue from run_dir/checkpoint.safetensors if present
    init_from: ''                # warm start from another run's checkpoint ('' = scratch)
    init_policy: ''              # warm start the actor from a policy file ('' = off)
    critic_warmup_updates: 0     # the first N updates train the critics only
    log_std_max_schedule: '{}'   # actor log-std cap from an env step on, '{400000: -4.0}'
    explorers: 0                 # local: the fleet's last N robots act with σ·e^Δ (0 = off)
    explorer_log_std_offset: 1.0 # local: Δ of the explorers' log σ
    explorer_push: 0.0           # local: η, the explorers' mean along the reward ascent
    explorer_states: keep        # local: keep | drop the explorers' states in the policy step
    step_check_robots: 0         # MuJoCo rollout test of each policy step on N robots (0 = off)
    step_check_steps: 250        # control steps of each step-check rollout
    step_check_noise: 0.0        # step-check action noise, multiple of the policy's σ
    rollback_unsafe: false       # local: an unsafe evaluation puts the last safe actor back
    rollback_margin: -1.0        # local: m/s over the best kept actor that rolls back (<0 off)
    rollback_backtrack: 0        # local: tries 1/2, 1/4, ... of the way back before a rollback
    rollback_noise_falls: -1     # local: most extra noisy falls over the last safe actor (<0 off)
    collector: local             # local (in-process fleet) | topic (/sdac/transitions)
    tensorboard: false           # also TensorBoard scalars in run_dir/tb
    # --- the node ---
    num_streams: 16              # topic: most actors (one replay stream each)
    transitions_topic: /sdac/transitions
    weights_topic: /sdac/policy_weights
    queue_depth: 1000            # topic: reliable subscription depth (messages = chunks)
    update_period: 0.05          # topic: s (wall) between update checks
    diagnostics_period: 1.0      # s (wall) between /diagnostics (local: every round)
    progress_period: 10.0        # topic: s (wall) between progress lines
    stats_window: 10000          # topic: transitions the reward / cost rates average over
    exit_when_done: true         # shut down after total_steps
