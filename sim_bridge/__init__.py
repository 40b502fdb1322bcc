"""MuJoCo simulation of legged robots described by data (config/robots/*.yaml + models/*.xml).

Never imports sdac_ros or rclpy at module level (the ROS node lives in sim_bridge.node).
"""
