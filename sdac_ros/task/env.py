"""`LocomotionEnv`: the locomotion task of the paper as a `VecEnv` over a sim_bridge Fleet.

One control step (50 Hz): validate a (N, n) → q* = controller.action_to_target(a, t) →
Fleet.step (10 × 2 ms physics with PD) → s' → reward (eq. 20), costs (N, 3) (eq. 20, CoM
from Pinocchio) and the next observation.

Episode ends:
* time limit: `episode_length` control steps → `truncated` (bootstrap from `final_obs`).
* a fall (Fleet.fallen: base z-axis points down, or base below the model's fall height) is NOT
  terminated (no early termination, as in the paper): the Fleet freezes that robot, and the
  observation, reward and costs of the step at which it fell repeat until the time limit.
* an unstable simulation (Fleet.unstable: NaN/inf state; the Fleet has already reset that
  robot) → info['unstable'] and the episode is cut early as `truncated`, with final_obs,
  reward and costs of that step replaced by those of the previous step (the last finite
  ones), so the learner bootstraps from a real state rather than through garbage; a learner
  may also drop such transitions using the flag.
Ended episodes reset automatically (Fleet.reset with the env's seeded Generator, a fresh
command, zeroed controller state).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sdac_ros.envs.base import StepResult, VecEnv, check_actions
from sdac_ros.task.com import CenterOfMass
from sdac_ros.task.config import COST_NAMES, TaskConfig
from sdac_ros.task.controller import LocomotionController
from sdac_ros.task.costs import costs, tilt_cos
from sdac_ros.task.gait import central_phases
from sdac_ros.task.observation import gravity_and_norm
from sdac_ros.task.rewards import reward, reward_terms
from sim_bridge.robot import COMMAND_KEYS, RobotSpec, load_robot

__all__ = ['LocomotionEnv']


class LocomotionEnv(VecEnv):
    """Velocity tracking on flat ground for N robots of one kind; K = 3 costs."""

    def __init__(self, robot: str | Path | RobotSpec, num_envs: int = 1,
                 config: TaskConfig | None = None, seed: int = 0, num_threads: int = 1) -> None:
        """robot: a robot name, a YAML path or a RobotSpec; num_envs: N; config: TaskConfig
        (paper defaults); seed: seeds the Fleet and the env's Generator (reset noise,
        commands, observation noise); num_threads: native threads of the Fleet."""
        from sim_bridge.simulator import Fleet

        if num_envs < 1:
            raise ValueError(f'num_envs must be >= 1, got {num_envs}')
        self.spec = robot if isinstance(robot, RobotSpec) else load_robot(robot)
        self.config = config if config is not None else TaskConfig()
        self.num_envs = int(num_envs)
        self.act_dim = self.spec.n_joints
        self.controller = LocomotionController(self.spec, self.num_envs, self.config)
        self.obs_dim = self.controller.obs_dim
        self.num_costs = len(COST_NAMES)
        self.cost_names = COST_NAMES
        self.cost_limits = tuple(float(d) for d in self.config.cost_limits)
        self.fleet = Fleet(self.spec, num_envs=self.num_envs, num_threads=num_threads, seed=seed)
        self.com = CenterOfMass(self.spec)
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        # training pushes (TaskConfig.push_interval): per-step probability Δt/T, or 0 (off)
        dt = self.spec.timestep * self.spec.substeps
        self._push_prob = (min(1.0, dt / self.config.push_interval)
                           if self.config.push_interval > 0.0 else 0.0)
        #: training assist scale s in [0, 1] (TaskConfig.assist_gains); the trainer sets it
        self.assist_scale = 1.0
        #: command curriculum scale c in (0, 1] (TaskConfig.command_curriculum_steps): each
        #: drawn command is multiplied by it; the trainer sets it, 1 = the full ranges
        self.command_scale = 1.0
        #: whether this task has a training harness at all (nonzero assist_gains)
        self.assisted = any(g > 0.0 for g in self.config.assist_gains)
        #: sin θ₀ and cos θ₀ of the harness's deadband (TaskConfig.assist_deadband_deg)
        theta0 = math.radians(self.config.assist_deadband_deg)
        self._assist_sin0, self._assist_cos0 = math.sin(theta0), math.cos(theta0)
        n, k = self.num_envs, self.num_costs
        # per-episode command [v_x m/s, v_y m/s, ω_z rad/s], (N, 3)
        self._cmd_lo = np.array([self.spec.command_ranges[c][0] for c in COMMAND_KEYS])
        self._cmd_hi = np.array([self.spec.command_ranges[c][1] for c in COMMAND_KEYS])
        # focused sub-ranges (TaskConfig.command_focus_*), inside the full ones
        self._focus_lo, self._focus_hi = self._cmd_lo.copy(), self._cmd_hi.copy()
        for key, (lo, hi) in (self.config.command_focus_ranges or {}).items():
            j = COMMAND_KEYS.index(key)
            if not self._cmd_lo[j] <= float(lo) <= float(hi) <= self._cmd_hi[j]:
                raise ValueError(f'command_focus_ranges[{key!r}] = [{lo}, {hi}] is not inside '
                                 f'the robot\'s range {list(self.spec.command_ranges[key])}')
            self._focus_lo[j], self._focus_hi[j] = float(lo), float(hi)
        self.commands = np.zeros((n, 3))
        self.episode_steps = np.zeros(n, dtype=np.int64)     # control steps in this episode
        self._frozen = np.zeros(n, dtype=bool)               # fell earlier in this episode
        self._frozen_obs = np.zeros((n, self.obs_dim), dtype=np.float32)
        self._frozen_reward = np.zeros(n)
        self._frozen_costs = np.zeros((n, k))
        self._last_obs = np.zeros((n, self.obs_dim), dtype=np.float32)  # what the agent saw
        self._last_reward = np.zeros(n)
        self._last_costs = np.zeros((n, k))
        self._com = np.zeros((n, 3))
        self._phase_offsets = np.asarray(self.spec.gait_phase_offsets, dtype=np.float64)
        #: RobotState after the last step, before auto-resets (after reset(): the reset state)
        self.last_state = None
        self.reset()

    # ------------------------------------------------------------------ commands
    def _sample_commands(self, m: int) -> np.ndarray:
        """(m, 3) commands: uniform in the robot's ranges (a `command_focus_fraction` of them
        uniform in the focused sub-ranges instead), times the curriculum's `command_scale`;
        or the fixed one."""
        if self.config.resample_commands:
            cmd = self._rng.uniform(self._cmd_lo, self._cmd_hi, size=(m, 3))
            if self.config.command_focus_fraction > 0.0:   # no extra draws when off
                focus = self._rng.random(m) < self.config.command_focus_fraction
                cmd[focus] = self._rng.uniform(self._focus_lo, self._focus_hi,
                                               size=(int(focus.sum()), 3))
            if self.command_scale != 1.0:      # the command curriculum: U(c·lo, c·hi)
                cmd *= self.command_scale
            return cmd
        return np.repeat(np.asarray(self.config.fixed_command, dtype=np.float64)[None], m, 0)

    def set_commands(self, commands, env_ids=None) -> None:
        """Override the current commands (N, 3) or those of `env_ids` (evaluation, teleop)."""
        commands = np.asarray(commands, dtype=np.float64)
        rows = slice(None) if env_ids is None else np.asarray(env_ids)
        target_shape = self.commands[rows].shape
        if commands.shape != target_shape or not np.all(np.isfinite(commands)):
            raise ValueError(f'commands must be finite with shape {target_shape}, '
                             f'got {commands.shape}')
        self.commands[rows] = commands

    # ------------------------------------------------------------------ reset
    def _observe(self, obs: np.ndarray) -> np.ndarray:
        """Observation noise (off by default), in place."""
        std = self.config.observation_noise_std
        if std > 0.0:
            obs += self._rng.normal(0.0, std, size=obs.shape).astype(np.float32)
        return obs

    def _reset_envs(self, ids: np.ndarray) -> np.ndarray:
        """Reset envs `ids` (index array); returns their first observations (m, obs_dim)."""
        self.fleet.reset(ids, rng=self._rng)
        self.controller.reset(ids)
        self.commands[ids] = self._sample_commands(len(ids))
        self.episode_steps[ids] = 0
        self._frozen[ids] = False
        self._last_reward[ids] = 0.0
        self._last_costs[ids] = 0.0
        state = self.fleet.state().take(ids)
        obs = self.controller.observation(state, self.commands[ids], self.fleet.time[ids],
                                          idx=ids)
        return self._observe(obs)

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every env; (N, obs_dim) float32. A seed re-seeds the env's Generator."""
        if seed is not None:
            self._seed = seed
            self._rng = np.random.default_rng(seed)
        self.fleet.reset(None, rng=self._rng)
        self.controller.reset()
        self.commands[:] = self._sample_commands(self.num_envs)
        self.episode_steps[:] = 0
        self._frozen[:] = False
        self._last_reward[:] = 0.0
        self._last_costs[:] = 0.0
        self.last_state = self.fleet.state()
        obs = self._observe(self.controller.observation(self.last_state, self.commands,
                                                        self.fleet.time))
        self._last_obs = obs.copy()
        return obs

    def observe(self) -> np.ndarray:
        """The current observation of every env without stepping, (N, obs_dim) float32: e.g.
        after changing `commands` mid-episode (the command slots change, the history does not;
        frozen envs give their frozen observation)."""
        obs = self._observe(self.controller.observation(self.fleet.state(), self.commands,
                                                        self.fleet.time))
        frozen = self._frozen
        obs[frozen] = self._frozen_obs[frozen]
        self._last_obs = obs.copy()
        return obs

    # ------------------------------------------------------------------ step
    def step(self, actions) -> StepResult:
        """One control step for every env; actions (N, n) in [−1, 1] (ValueError otherwise)."""
        a = check_actions(actions, self.num_envs, self.act_dim)
        fleet, ctrl, spec = self.fleet, self.controller, self.spec
        if self._push_prob > 0.0:
            self._push()
        # a → filtered → q* (joint targets), at the time of s
        fleet.step(ctrl.action_to_target(a, fleet.time, validate=False), validate=False,
                   base_torque=self._assist_torque())
        state = fleet.state()
        self.last_state = state                         # s' (before any auto-reset)
        t = fleet.time                                  # (N,) s, gait clock of s'
        # reward (eq. 20) and its logged terms
        terms = reward_terms(state, self.commands)
        r = reward(state, self.commands, self.config, terms)
        # costs (eq. 20), CoM from Pinocchio on the full MuJoCo coordinates
        com_z = self.com.from_qpos(fleet.qpos, out=self._com)[:, 2]
        # gait clock and gravity of s', shared by the costs and the observation
        phi = central_phases(t, self._phase_offsets, self.config.gait_frequency)
        sin_cos = (np.sin(phi), np.cos(phi))
        gn = gravity_and_norm(state.base_quat)
        c = costs(state, t, com_z, self._phase_offsets, spec.tilt_threshold,
                  spec.com_height_threshold, self.config, sin_phases=sin_cos[0],
                  gravity_norm=gn)
        if self._assist_sin0 > 0.0 and self.assisted and self.assist_scale > 0.0:
            # a wall harness: every step past θ₀ is a fall-like tilt cost (assist_deadband_deg)
            c[:, 0] = np.maximum(c[:, 0], tilt_cos(state.base_quat, gn) < self._assist_cos0)
        obs = ctrl.observation(state, self.commands, t, sin_cos=sin_cos, gravity_norm=gn)
        if self.config.observation_noise_std > 0.0:
            self._observe(obs)
        frozen = self._frozen
        if fleet.fallen.any():   # (frozen ⊆ fleet.fallen: both latch until the reset)
            # fallen at an earlier step: frozen, repeat what was stored at the fall
            if frozen.any():
                obs[frozen] = self._frozen_obs[frozen]
                r[frozen] = self._frozen_reward[frozen]
                c[frozen] = self._frozen_costs[frozen]
            # fallen at this step: store what repeats from now on
            newly = fleet.fallen & ~frozen
            self._frozen_obs[newly] = obs[newly]
            self._frozen_reward[newly] = r[newly]
            self._frozen_costs[newly] = c[newly]
            frozen |= newly
        # NaN/inf simulation: keep the last finite observation, reward and costs
        unstable = fleet.unstable.copy()
        if unstable.any():
            obs[unstable] = self._last_obs[unstable]
            r[unstable] = self._last_reward[unstable]
            c[unstable] = self._last_costs[unstable]
        self.episode_steps += 1
        truncated = self.episode_steps >= self.config.episode_length
        truncated |= unstable
        info = {'fallen': frozen.copy(), 'unstable': unstable, 'reward_terms': terms,
                'com_height': com_z.copy()}
        self._last_reward = r.copy()
        self._last_costs = c.copy()
        if truncated.any():
            final_obs = obs.copy()
            ids = np.flatnonzero(truncated)
            obs[ids] = self._reset_envs(ids)
        else:
            final_obs = obs
        self._last_obs = obs.copy()
        return StepResult(obs=obs, reward=r, costs=c, terminated=np.zeros_like(truncated),
                          truncated=truncated, final_obs=final_obs, info=info)

    def _push(self) -> None:
        """Training pushes (TaskConfig.push_interval, push_velocity): each standing robot is
        pushed with probability Δt/T; a push adds Δv ~ U(−p, p)² to its base's horizontal
        world velocity (the free joint's qvel[0:2]) before this step's physics, so s' shows
        it and s did not."""
        hit = np.flatnonzero((self._rng.random(self.num_envs) < self._push_prob)
                             & ~self.fleet.fallen)
        if hit.size:
            p = self.config.push_velocity
            qvel = self.fleet.qvel
            qvel[hit, 0:2] += self._rng.uniform(-p, p, size=(hit.size, 2))

    def _assist_torque(self) -> np.ndarray | None:
        """The training harness (TaskConfig.assist_gains) for this step, (N, 3) world axes,
        N m, or None when it is off: τ = s·(k_p·(z_b × ẑ) − k_d·ω_h).

        With the base quaternion (w, x, y, z), R's first two rows are
        (1 − 2(y² + z²), 2(xy − wz), 2(xz + wy)) and (2(xy + wz), 1 − 2(x² + z²), 2(yz − wx));
        z_b = R's last column, so z_b × ẑ = (z_b,y, −z_b,x, 0), and ω_h = those two rows times
        ω_b, the free joint's angular velocity in base axes. With a deadband θ₀ the spring
        pulls on sin θ − sin θ₀ (k_p·(1 − sin θ₀/|z_b × ẑ|)) and the whole torque is 0 while
        |z_b × ẑ| = sin θ ≤ sin θ₀. Fallen robots get 0, and with τ_max > 0
        (TaskConfig.assist_torque_max) |τ| is saturated at τ_max."""
        s = float(self.assist_scale)
        if not self.assisted or s <= 0.0:
            return None
        k_p, k_d = self.config.assist_gains
        qpos, qvel = self.fleet.qpos, self.fleet.qvel
        w, x, y, z = qpos[:, 3], qpos[:, 4], qpos[:, 5], qpos[:, 6]
        zb_x, zb_y = 2.0 * (x * z + w * y), 2.0 * (y * z - w * x)
        o1, o2, o3 = qvel[:, 3], qvel[:, 4], qvel[:, 5]
        wx = (1.0 - 2.0 * (y * y + z * z)) * o1 + 2.0 * (x * y - w * z) * o2 + zb_x * o3
        wy = 2.0 * (x * y + w * z) * o1 + (1.0 - 2.0 * (x * x + z * z)) * o2 + zb_y * o3
        tau = np.zeros((self.num_envs, 3))
        spring = k_p                          # N m/rad; per robot past a deadband's edge
        if self._assist_sin0 > 0.0:
            sin_tilt = np.hypot(zb_x, zb_y) / (w * w + x * x + y * y + z * z)   # |q| ≠ 1 too
            engaged = sin_tilt > self._assist_sin0
            spring = np.where(engaged, k_p * (1.0 - self._assist_sin0
                                              / np.maximum(sin_tilt, self._assist_sin0)), 0.0)
            wx, wy = wx * engaged, wy * engaged
        tau[:, 0] = s * (spring * zb_y - k_d * wx)
        tau[:, 1] = s * (-spring * zb_x - k_d * wy)
        tau[self.fleet.fallen] = 0.0          # not stepped anyway; nothing to hold up
        tau_max = self.config.assist_torque_max
        if tau_max > 0.0:                     # τ·min(1, τ_max/|τ|)
            norm = np.hypot(tau[:, 0], tau[:, 1])
            tau *= (tau_max / np.maximum(norm, tau_max))[:, None]
        return tau

    def close(self) -> None:
        close = getattr(self.fleet, 'close', None)
        if close is not None:
            close()
