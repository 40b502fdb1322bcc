"""rclpy adapters: message conversion (`messages`) and the nodes (policy, train, record).

Only this package (and `sim_bridge.node`) imports rclpy; every node converts messages with
`sdac_ros.nodes.messages` and calls the pure core (task, agent, training).
"""
