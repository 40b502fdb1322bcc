# record_node parameters (sdac_ros/nodes/record_node.py declares each with a description).
/**:
  ros__parameters:
    topics:                      # recorded once a publisher appears
      - /joint_states
      - /imu/data
      - /odom
      - /foot_contacts
      - /cmd_vel
      - /joint_commands
      - /diagnostics
      - /clock
    output: ''                   # bag directory (new); '' = bags/sdac_<date>_<time>
    discovery_period: 0.5        # s between searches of the graph for missing topics
    max_duration: 0.0            # s (wall) then close the bag; 0 = until SIGINT/SIGTERM
    qos_depth: 100               # history depth of each recording subscription
