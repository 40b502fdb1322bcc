"""The measured state of N robots: what the simulator (or a robot driver via ROS topics)
hands to the locomotion task. Shared by the fleet, the task and the ROS nodes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ['RobotState']


@dataclass
class RobotState:
    """Batched robot state; the leading dimension is the robot index N."""

    base_pos: np.ndarray      # (N, 3) base position in the world frame, m
    base_quat: np.ndarray     # (N, 4) base orientation, world ← base, (w, x, y, z)
    base_lin_vel: np.ndarray  # (N, 3) base linear velocity in the base frame, m/s
    base_ang_vel: np.ndarray  # (N, 3) base angular velocity in the base frame, rad/s
    joint_pos: np.ndarray     # (N, n) actuated joint positions in the robot's joint order, rad
    joint_vel: np.ndarray     # (N, n) joint velocities, rad/s
    joint_torque: np.ndarray  # (N, n) actuator torques applied at the last physics step, N·m
    foot_contact: np.ndarray  # (N, n_legs) bool, foot touches the ground

    @property
    def num(self) -> int:
        return self.base_pos.shape[0]

    def take(self, idx) -> 'RobotState':
        """The sub-batch of robots `idx` (an index array or slice)."""
        return RobotState(**{k: v[idx] for k, v in self.__dict__.items()})
