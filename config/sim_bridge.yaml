# sim_bridge_node parameters (sim_bridge/node.py declares each with a description and range).
/**:
  ros__parameters:
    robot: mini_cheetah          # config/robots/<robot>.yaml (or a path to a robot YAML)
    mode: lockstep               # lockstep: one control step per /joint_commands | realtime
    command_source: topic        # topic: the user publishes /cmd_vel | random: training commands
    publish_rate: 50.0           # Hz of sim time (control rate / k; lockstep: 50)
    realtime_factor: 1.0         # realtime mode: sim seconds per wall second
    seed: 0                      # reset noise and random commands
    viewer: false                # MuJoCo passive viewer (needs a display)
    episode_length: 500          # control steps per random command
    auto_reset: false            # reset the robot every episode_length steps
    lockstep_heartbeat: 0.5      # s (wall) without a command before the state is re-sent
    diagnostics_period: 1.0      # s (wall) between /diagnostics messages
    odom_frame: odom
    base_frame: base_link
