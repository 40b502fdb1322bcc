"""Vectorised constrained environments (the interface the SDAC agent trains on)."""
from sdac_ros.envs.base import StepResult, VecEnv, check_actions

__all__ = ['StepResult', 'VecEnv', 'check_actions']
