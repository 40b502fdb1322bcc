"""Reward of the locomotion task (supplement eq. 20).

R = scale·(w_v·‖v_xy − v_xy^cmd‖² + w_ω·(ω_z − ω_z^cmd)² + w_p·Σ_i |τ_i·q̇_i|),
scale = −0.1, w_v = w_ω = 1, w_p = 1e-3 (TaskConfig). Velocities are the base's, in the base
frame. Each term is a short function on batched arrays (N robots); costs live in `costs.py`
and are never folded into the reward.
"""
from __future__ import annotations

import numpy as np

from sdac_ros.task.config import TaskConfig
from sim_bridge.state import RobotState

__all__ = ['reward', 'reward_terms', 'REWARD_TERMS']

#: names of the logged reward terms (unweighted, before the scale)
REWARD_TERMS: tuple[str, ...] = ('lin_vel', 'ang_vel', 'power')


def _reward_lin_vel(base_lin_vel: np.ndarray, command: np.ndarray) -> np.ndarray:
    """‖v_xy − v_xy^cmd‖², (m/s)². base_lin_vel (N, 3) base frame; command (N, 3)."""
    # squared planar velocity error
    err = base_lin_vel[:, :2] - command[:, :2]
    return (err * err).sum(axis=1)


def _reward_ang_vel(base_ang_vel: np.ndarray, command: np.ndarray) -> np.ndarray:
    """(ω_z − ω_z^cmd)², (rad/s)². base_ang_vel (N, 3) base frame; command (N, 3)."""
    # squared yaw-rate error
    err = base_ang_vel[:, 2] - command[:, 2]
    return err * err


def _reward_power(joint_torque: np.ndarray, joint_vel: np.ndarray) -> np.ndarray:
    """Σ_i |τ_i·q̇_i|, W. joint_torque (N, n) N·m, joint_vel (N, n) rad/s."""
    # mechanical power of every actuator, absolute, summed
    return np.abs(joint_torque * joint_vel).sum(axis=1)


def reward_terms(state: RobotState, command: np.ndarray) -> dict[str, np.ndarray]:
    """The unweighted terms of eq. 20, each (N,), keyed by REWARD_TERMS."""
    return {'lin_vel': _reward_lin_vel(state.base_lin_vel, command),
            'ang_vel': _reward_ang_vel(state.base_ang_vel, command),
            'power': _reward_power(state.joint_torque, state.joint_vel)}


def reward(state: RobotState, command: np.ndarray, config: TaskConfig,
           terms: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """R of eq. 20 for the state s' after a step. command (N, 3) [v_x, v_y, ω_z]. Returns (N,).

    `terms` (from `reward_terms`) may be passed to avoid computing them twice.
    """
    if terms is None:
        terms = reward_terms(state, np.asarray(command, dtype=np.float64))
    # R = scale·(w_v·lin + w_ω·ang + w_p·power)
    return config.reward_scale * (config.lin_vel_weight * terms['lin_vel']
                                  + config.ang_vel_weight * terms['ang_vel']
                                  + config.power_weight * terms['power'])
