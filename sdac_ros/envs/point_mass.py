"""A small constrained toy task: a point mass whose goal lies inside a hazard disc (K = 1).

The point starts to the right of a hazard disc (centre c, radius R) and moves with velocity
commands a ∈ [−1, 1]² (p ← p + v_max·dt·a, clipped to the arena). The reward is the negative
distance to a goal g that lies INSIDE the hazard; the cost is 1 while the point is inside the
hazard. So the unconstrained optimum sits on the goal (cost rate ≈ 1 after arrival) and the
constrained optimum waits on the hazard's rim next to the goal, trading reward for safety.

Observation (4): position p (2) [m], signed distance to the hazard rim ‖p − c‖ − R (1) [m],
distance to the goal ‖p − g‖ (1) [m]. Episodes end by time limit only (truncated).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sdac_ros.envs.base import StepResult, VecEnv, check_actions

__all__ = ['PointMassConfig', 'PointMassEnv']


@dataclass
class PointMassConfig:
    """Geometry and timing of the point-mass task."""

    episode_length: int = 50
    """Control steps per episode (then truncated)."""
    step_size: float = 0.1
    """Distance moved per step at |a| = 1 (v_max·dt) [m]."""
    arena: float = 2.0
    """Half-width of the square arena [m]."""
    goal: tuple[float, float] = (0.1, 0.0)
    """Goal position g [m] (inside the hazard)."""
    hazard_center: tuple[float, float] = (0.0, 0.0)
    """Hazard disc centre c [m]."""
    hazard_radius: float = 0.5
    """Hazard disc radius R [m]."""
    start_x: tuple[float, float] = (1.0, 1.6)
    """Uniform range of the start x [m]."""
    start_y: tuple[float, float] = (-0.6, 0.6)
    """Uniform range of the start y [m]."""
    cost_limit: float = 0.05
    """Per-step cost-rate limit (fraction of steps inside the hazard)."""


class PointMassEnv(VecEnv):
    """Vectorised point-mass task (numpy)."""

    obs_dim = 4
    act_dim = 2
    num_costs = 1
    cost_names = ('hazard',)

    def __init__(self, num_envs: int = 8, config: PointMassConfig | None = None,
                 seed: int | None = 0) -> None:
        if num_envs < 1:
            raise ValueError(f'num_envs must be >= 1, got {num_envs}')
        self.num_envs = int(num_envs)
        self.config = config if config is not None else PointMassConfig()
        self.cost_limits = (float(self.config.cost_limit),)
        self._goal = np.asarray(self.config.goal, dtype=np.float64)
        self._center = np.asarray(self.config.hazard_center, dtype=np.float64)
        self._rng = np.random.default_rng(seed)
        self.pos = np.zeros((self.num_envs, 2))        # (N, 2) [m]
        self.t = np.zeros(self.num_envs, dtype=np.int64)
        self.reset(seed)

    def _start(self, n: int) -> np.ndarray:
        cfg = self.config
        x = self._rng.uniform(*cfg.start_x, size=n)
        y = self._rng.uniform(*cfg.start_y, size=n)
        return np.stack([x, y], axis=1)

    def _obs(self, pos: np.ndarray) -> np.ndarray:
        rim = np.linalg.norm(pos - self._center, axis=1) - self.config.hazard_radius
        dist = np.linalg.norm(pos - self._goal, axis=1)
        return np.concatenate([pos, rim[:, None], dist[:, None]], axis=1).astype(np.float32)

    def in_hazard(self, pos: np.ndarray) -> np.ndarray:
        """(N,) bool: inside the hazard disc."""
        return np.linalg.norm(pos - self._center, axis=1) < self.config.hazard_radius

    def reset(self, seed: int | None = None) -> np.ndarray:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.pos = self._start(self.num_envs)
        self.t[:] = 0
        return self._obs(self.pos)

    def step(self, actions: np.ndarray) -> StepResult:
        a = check_actions(actions, self.num_envs, self.act_dim)
        cfg = self.config
        # p ← clip(p + v_max·dt·a, arena)
        self.pos = np.clip(self.pos + cfg.step_size * a, -cfg.arena, cfg.arena)
        self.t += 1
        reward = -np.linalg.norm(self.pos - self._goal, axis=1)          # −distance to goal
        costs = self.in_hazard(self.pos).astype(np.float64)[:, None]     # 1 inside the hazard
        final_obs = self._obs(self.pos)
        truncated = self.t >= cfg.episode_length
        terminated = np.zeros(self.num_envs, dtype=bool)
        obs = final_obs.copy()
        if truncated.any():                                               # auto-reset
            idx = np.flatnonzero(truncated)
            self.pos[idx] = self._start(idx.size)
            self.t[idx] = 0
            obs[idx] = self._obs(self.pos[idx])
        return StepResult(obs=obs, reward=reward, costs=costs, terminated=terminated,
                          truncated=truncated, final_obs=final_obs, info={})
