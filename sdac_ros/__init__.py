"""sdac_ros: SDAC (Safe Distributional Actor-Critic) for legged locomotion on ROS 2.

Layers, bottom to top (nothing imports upwards):
  sim_bridge        MuJoCo robots, simulator, fleet (no sdac_ros, no rclpy)
  sdac_ros.agent    SDAC in torch (no rclpy, no MuJoCo)
  sdac_ros.envs     the vectorised constrained-environment interface + toy tasks
  sdac_ros.task     the locomotion task on top of sim_bridge
  sdac_ros.training training loop, evaluation, export
  sdac_ros.nodes    rclpy adapters
"""
import os as _os

# torch's OpenMP threads spin-wait on each other by default; on a small shared machine that
# made the trust-region step 5-20x slower. Must be set before torch is imported.
_os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')

__version__ = '0.1.0'
