# policy_node parameters (sdac_ros/nodes/policy_node.py declares each with a description).
/**:
  ros__parameters:
    use_sim_time: true           # ROS time = /clock of sim_bridge_node
    robot: mini_cheetah          # config/robots/<robot>.yaml (or a path to a robot YAML)
    policy_path: ''              # '' = policies/<robot>.safetensors (checkpoint or export)
    random_init: false           # with policy_path '': an untrained actor (tests, collection)
    random_init_preset: fast     # SDAC preset of the untrained actor's sizes (match the learner)
    seed: 0
    deterministic: true          # mean action (collect mode always samples)
    trigger: state               # state: act on each new state | timer: control_rate on ROS time
    control_rate: 50.0           # Hz of ROS time (trigger: timer)
    sync_slop: 0.0               # s between the four state stamps; 0 = identical; < 0 = latest
    state_qos: reliable          # reliable | best_effort (state subscriptions)
    watchdog_timeout: 0.25       # s (wall) without /joint_states before the damped safe stand
    safe_stand_ramp: 0.5         # s (wall) ramp of the targets to the default pose
    cmd_vel_timeout: 0.0         # s without /cmd_vel before the command becomes zero; 0 = off
    out_of_range: clamp          # /cmd_vel past the limits: clamp | drop
    # vx_range: [-1.0, 2.0]      # /cmd_vel limits; default: the robot's training ranges
    # vy_range: [0.0, 0.0]
    # wz_range: [-0.5, 0.5]
    task: '{}'                   # TaskConfig overrides the policy was trained with (YAML map)
    collect: false               # publish transitions on /sdac/transitions
    actor_id: 0                  # actor id in the transitions layout
    chunk_length: 50             # transitions per message
    episode_length: 500          # collect: steps per episode, then truncated + reset
    reset_service: sim_bridge_node/reset
    transitions_topic: /sdac/transitions
    weights_topic: /sdac/policy_weights
    diagnostics_period: 1.0      # s (wall)
