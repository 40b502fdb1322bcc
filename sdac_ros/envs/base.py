"""The vectorised constrained-environment interface (Gymnasium / Safety-Gymnasium spirit).

A `VecEnv` runs `num_envs` copies of a task in lockstep. Each step returns a reward and
a vector of K costs per copy, and keeps the two kinds of episode end apart:

* ``terminated`` — a true failure / terminal state: the TD target does not bootstrap
  (d_t = 1 in Algorithm 1).
* ``truncated``  — a time-limit cut: the target bootstraps from ``final_obs``.

Copies that end are reset automatically; ``StepResult.obs`` is then the first observation
of the next episode and ``StepResult.final_obs`` the last observation of the ended one.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

__all__ = ['StepResult', 'VecEnv', 'check_actions']


@dataclass
class StepResult:
    """One vectorised step. N = num_envs, K = num_costs."""

    obs: np.ndarray         # (N, obs_dim) float32, next observation (after auto-reset)
    reward: np.ndarray      # (N,) float64
    costs: np.ndarray       # (N, K) float64
    terminated: np.ndarray  # (N,) bool, true failure: no bootstrap
    truncated: np.ndarray   # (N,) bool, time limit: bootstrap from final_obs
    final_obs: np.ndarray   # (N, obs_dim) observation before auto-reset (== obs where not done)
    info: dict              # extra per-step arrays, e.g. 'fallen' (N,), 'unstable' (N,)

    @property
    def done(self) -> np.ndarray:
        return self.terminated | self.truncated


class VecEnv(abc.ABC):
    """Abstract vectorised constrained environment."""

    num_envs: int
    obs_dim: int
    act_dim: int
    num_costs: int
    #: names of the K cost signals, e.g. ('tilt', 'com_height', 'contact_timing')
    cost_names: tuple[str, ...]
    #: per-step cost-rate limits (d_k·(1 − γ)), one per cost
    cost_limits: tuple[float, ...]

    @abc.abstractmethod
    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every copy; returns (N, obs_dim). Same seed → same episodes."""

    @abc.abstractmethod
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every copy by one control step; actions (N, act_dim) in [−1, 1]."""

    def close(self) -> None:
        """Release resources (threads, renderers)."""


def check_actions(actions, num_envs: int, act_dim: int) -> np.ndarray:
    """Validate a batch of actions; raise a clear error on a wrong shape or a non-finite value.

    Returns the actions as a float64 array clipped to [−1, 1].
    """
    a = np.asarray(actions, dtype=np.float64)
    if a.shape != (num_envs, act_dim):
        raise ValueError(f'actions must have shape ({num_envs}, {act_dim}), got {a.shape}')
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f'actions contain NaN/inf (first at env {bad[0]}, dim {bad[1]})')
    # np.minimum/np.maximum: same result as np.clip, less overhead on the hot path
    return np.maximum(np.minimum(a, 1.0), -1.0)
