"""The locomotion task of the paper (supplement section B, eq. 19-20) on top of sim_bridge.

Pure functions on batched numpy arrays (gait clock, observation layout, reward, costs), the
Pinocchio centre of mass, a per-robot controller shared by training and the ROS policy_node,
and the `LocomotionEnv` VecEnv used for training. No rclpy.
"""
from sdac_ros.task.com import CenterOfMass
from sdac_ros.task.config import COST_NAMES, TaskConfig
from sdac_ros.task.controller import LocomotionController, foot_lift_offsets
from sdac_ros.task.costs import costs, tilt_cos
from sdac_ros.task.env import LocomotionEnv
from sdac_ros.task.gait import central_phases, measured_contact, planned_contact, swing_profile
from sdac_ros.task.observation import (gravity_and_norm, observation_dim, observation_layout,
                                       projected_gravity)
from sdac_ros.task.rewards import REWARD_TERMS, reward, reward_terms

__all__ = ['CenterOfMass', 'COST_NAMES', 'TaskConfig', 'LocomotionController',
           'foot_lift_offsets', 'costs', 'tilt_cos', 'LocomotionEnv', 'central_phases',
           'measured_contact', 'planned_contact', 'swing_profile', 'gravity_and_norm',
           'observation_dim', 'observation_layout', 'projected_gravity', 'REWARD_TERMS', 'reward',
           'reward_terms']
