"""The per-robot half of the locomotion task: gait clock, action filter, history, observation.

Shared by training (`LocomotionEnv`) and the ROS policy_node, which builds `RobotState`s from
messages; it therefore knows nothing of the simulator. Call order per control step:

    obs = ctrl.observation(state_t, command, t)        # remembers q_t, q̇_t
    q_target = ctrl.action_to_target(policy(obs), t)   # filter, q_ref, clip; records history

The history entry written by `action_to_target` at step t is (q*_t − q_t, q̇_t, q*_t), with
(q_t, q̇_t) from the state of the preceding `observation` call, so the observation at t + 1
holds steps t and t − 1.

Mirroring (TaskConfig.mirror, the public code's): while sin φ_0(t) < 0 the observation is
that of the robot's mirror image M (the reflection y → −y: legs swapped by the robot's
`mirror` data, joint angles mapped q'_i = s_i·q_{j(i)}, lateral velocities and roll/yaw
rates negated), and the action is read in the mirrored frame: a = M(a'). M is an
involution, so both directions are one index map with signs, o'_k = S_k·o_{P(k)}. The
filter, the history and q_ref stay in the robot's own frame.
"""
from __future__ import annotations

import numpy as np

from sdac_ros.envs.base import check_actions
from sdac_ros.task.config import TaskConfig
from sdac_ros.task.gait import central_phases, swing_profile
from sdac_ros.task.trajectory import StrideGenerator, foot_ik, posed_model, standing_feet
from sdac_ros.task.observation import (HISTORY_STEPS, gravity_and_norm, observation_dim,
                                       observation_layout)
from sim_bridge.state import RobotState

__all__ = ['LocomotionController', 'foot_lift_offsets']


def foot_lift_offsets(spec, height: float, iterations: int = 50) -> np.ndarray:
    """Joint offsets that lift each foot by `height` m, (n_legs, n) rad (trajectory generator).

    Inverse kinematics at the standing pose (base level at init_height, joints at q_ref): for
    foot site i, Gauss-Newton steps δq = pinv(J_i)·(p_goal − p_i) move the site to its standing
    position + (0, 0, h), J_i the (3, n) world-frame position Jacobian w.r.t. the actuated
    joints. Joints that do not move foot i have zero columns and stay put, so the offset lives
    on leg i only (for a 3-joint leg: thigh and knee). Uses MuJoCo on the robot's MJCF.
    """
    model = posed_model(spec)
    mj, data, place, _ = model
    lower = np.asarray(spec.q_lower, dtype=np.float64)
    upper = np.asarray(spec.q_upper, dtype=np.float64)

    q_ref = np.asarray(spec.default_q, dtype=np.float64)
    offsets = np.zeros((spec.n_legs, spec.n_joints))
    for i, site in enumerate(spec.foot_sites):
        sid = mj.site(site).id
        place(q_ref)
        goal = data.site_xpos[sid] + np.array([0.0, 0.0, height])   # lifted foot, world, m
        # Gauss-Newton δq = pinv(J)·e, kept inside the joint limits
        q = foot_ik(model, sid, goal, q_ref, lower, upper, iterations, tol=1e-6)
        offsets[i] = q - q_ref
    # round-off of joints that do not move the foot → exactly 0
    offsets[np.abs(offsets) < 1e-9] = 0.0
    return offsets


def ankle_axis_signs(spec) -> np.ndarray:
    """Per leg, s_i = +1 or −1: the ankle joint's axis is s_i × the base's y axis (at the
    standing pose, base level), so s_i·δ on the joint turns the sole by δ about +y."""
    mj, data, place, _ = posed_model(spec)
    place(np.asarray(spec.default_q, dtype=np.float64))
    R = data.xmat[mj.body(spec.base_body).id].reshape(3, 3)
    return np.array([np.sign((R.T @ data.xaxis[mj.joint(spec.joint_names[j]).id])[1])
                     for j in spec.ankle_joints])


#: lift used to linearise the levelling term's leg offsets, m
_LEVEL_H = 0.01


class LocomotionController:
    """Gait clock, action filter and observation history for `num` robots of one kind."""

    def __init__(self, spec, num: int = 1, config: TaskConfig | None = None) -> None:
        if num < 1:
            raise ValueError(f'num must be >= 1, got {num}')
        self.spec = spec
        self.num = int(num)
        self.config = config if config is not None else TaskConfig()
        self.n_joints, self.n_legs = int(spec.n_joints), int(spec.n_legs)
        self.obs_dim = observation_dim(self.n_joints, self.n_legs)
        self.layout = observation_layout(self.n_joints, self.n_legs)
        self.q_lower = np.asarray(spec.q_lower, dtype=np.float64)     # (n,) rad
        self.q_upper = np.asarray(spec.q_upper, dtype=np.float64)     # (n,) rad
        self.q_ref = np.asarray(spec.default_q, dtype=np.float64)     # (n,) rad, standing pose
        self.q_span = self.q_upper - self.q_lower                     # (n,) rad
        self.phase_offsets = np.asarray(spec.gait_phase_offsets, dtype=np.float64)  # (n_legs,)
        if self.phase_offsets.shape != (self.n_legs,):
            raise ValueError(f'gait_phase_offsets must have {self.n_legs} values, '
                             f'got {self.phase_offsets.shape}')
        #: (n_legs, n) trajectory-generator joint offsets for a full foot lift, or None (off)
        cfg = self.config
        self.tg_offsets = (foot_lift_offsets(spec, cfg.foot_lift_height)
                           if cfg.use_trajectory_generator and cfg.stride_gain == 0.0 else None)
        #: command-driven stride + lift (StrideGenerator), or None (off)
        self.stride = (StrideGenerator(spec, cfg.gait_frequency, cfg.foot_lift_height,
                                       cfg.stride_gain)
                       if cfg.use_trajectory_generator and cfg.stride_gain > 0.0 else None)
        #: levelling term (TaskConfig.attitude_gains): per-metre lift offsets (n_legs, n) and
        #: the feet's (x, y) in the base frame at the standing pose (n_legs, 2), or None (off)
        self.attitude = None
        if any(float(k) != 0.0 for k in cfg.attitude_gains):
            self.attitude = (foot_lift_offsets(spec, _LEVEL_H) / _LEVEL_H,
                             standing_feet(spec)[:, :2],          # base at x = y = 0
                             np.asarray(cfg.attitude_gains, dtype=np.float64))
        #: ankle term (TaskConfig.ankle_gains): the ankle joints' indices (n_legs,), the sign
        #: s_i of each one's axis along the base y axis, and (k_θ, k_θ̇); or None (off)
        self.ankle = None
        if any(float(k) != 0.0 for k in cfg.ankle_gains):
            if spec.ankle_joints is None:
                raise ValueError(f'ankle_gains {tuple(cfg.ankle_gains)} need the robot\'s '
                                 f'ankle_joints ({spec.source} has none)')
            self.ankle = (np.asarray(spec.ankle_joints), ankle_axis_signs(spec),
                          np.asarray(cfg.ankle_gains, dtype=np.float64))
        #: swing-leg placement term (TaskConfig.placement_gains), or None (off)
        self.placement = None
        if any(float(k) != 0.0 for k in cfg.placement_gains):
            from sdac_ros.task.placement import FootPlacement
            self.placement = FootPlacement(spec, cfg.placement_gains)
        n = self.n_joints
        self._place = np.zeros((self.num, n))        # placement offsets of the last observation
        self._att = np.zeros((self.num, 4))          # (φ, ω_x, θ, ω_y) of the last observation
        self._a_f = np.zeros((self.num, n))                           # filtered action a_f
        # history: [err, q̇, q*] × [newest, older] × n; reshape(num, 6n) = observation order
        self._hist = np.zeros((self.num, 3, HISTORY_STEPS, n))
        self._last_q = np.zeros((self.num, n))                        # q of the last obs, rad
        self._last_qd = np.zeros((self.num, n))                       # q̇ of the last obs
        self._last_cmd = np.zeros((self.num, 3))                      # command of the last obs
        self._buf = np.zeros((self.num, self.obs_dim))                # observation work array
        lo = self.layout
        self._s_cmd_v = lo['command_lin_vel'].start
        self._s_cmd_w = lo['command_ang_vel'].start + 2
        self._s_grav = lo['gravity']
        self._s_lin, self._s_ang = lo['base_lin_vel'], lo['base_ang_vel']
        self._s_q, self._s_qd = lo['joint_pos'], lo['joint_vel']
        ph = lo['phase']
        self._s_cos = slice(ph.start, ph.stop, 2)
        self._s_sin = slice(ph.start + 1, ph.stop, 2)
        self._s_hist = slice(lo['hist_joint_err'].start, self.obs_dim)
        #: mirror maps (TaskConfig.mirror): observation o'_k = S_k·o_{P(k)}, action likewise
        self.mirror = None
        if cfg.mirror:
            if spec.mirror is None:
                raise ValueError(f'task mirror is on but robot {spec.name!r} has no `mirror` '
                                 f'data in {spec.source}')
            self.mirror = self._mirror_maps(spec.mirror)

    def _mirror_maps(self, m):
        """(P, S) of the observation and (p, s) of the action for mirror data `m`."""
        P, S = np.arange(self.obs_dim), np.ones(self.obs_dim)
        lo = self.layout
        # lateral / yaw entries of the 3-vectors (x, y, z): linear vectors negate y, axial
        # vectors (angular velocities) negate x and z under y → −y
        for part, signs in (('command_lin_vel', (1, -1, 1)), ('command_ang_vel', (-1, 1, -1)),
                            ('gravity', (1, -1, 1)), ('base_lin_vel', (1, -1, 1)),
                            ('base_ang_vel', (-1, 1, -1))):
            S[lo[part]] = signs
        n = self.n_joints
        blocks = [lo['joint_pos'].start, lo['joint_vel'].start]
        blocks += [lo[h].start + k * n for h in ('hist_joint_err', 'hist_joint_vel',
                                                 'hist_joint_target')
                   for k in range(HISTORY_STEPS)]
        for b in blocks:
            P[b:b + n] = b + m.joints
            S[b:b + n] = m.signs
        ph = lo['phase'].start       # (cos φ_i, sin φ_i) of leg i ← those of its mirror leg
        for i, j in enumerate(m.legs):
            P[ph + 2 * i: ph + 2 * i + 2] = ph + 2 * j + np.arange(2)
        return P, S, np.asarray(m.joints), np.asarray(m.signs, dtype=np.float64)

    def mirrored(self, t) -> np.ndarray:
        """(N,) bool: whether the policy sees the mirror image at time t (sin φ_0(t) < 0);
        all False when mirroring is off."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if self.mirror is None:
            return np.zeros(t.shape[0], dtype=bool)
        return np.sin(self.phases(t)[:, 0]) < 0.0

    # ------------------------------------------------------------------ state handling
    def reset(self, idx=None) -> None:
        """Zero the action filter, the history and the remembered state of robots `idx`."""
        rows = slice(None) if idx is None else idx
        self._a_f[rows] = 0.0
        self._hist[rows] = 0.0
        self._last_q[rows] = 0.0
        self._last_qd[rows] = 0.0
        self._last_cmd[rows] = 0.0
        self._att[rows] = 0.0
        self._place[rows] = 0.0

    def _rows(self, idx, m: int, what: str):
        """Row selector for `idx` and a check that the batch has the matching size."""
        if idx is None:
            if m != self.num:
                raise ValueError(f'{what} has {m} robots, the controller {self.num}')
            return slice(None)
        rows = np.asarray(idx)
        if rows.dtype == bool:
            rows = np.flatnonzero(rows)
        if rows.shape != (m,):
            raise ValueError(f'{what} has {m} robots but idx selects {rows.shape}')
        return rows

    @staticmethod
    def _times(t, m: int) -> np.ndarray:
        """t as a (m,) float64 array (a scalar is broadcast)."""
        t = np.asarray(t, dtype=np.float64)
        if t.ndim == 0:
            return np.full(m, float(t))
        if t.shape != (m,):
            raise ValueError(f't must be a scalar or have shape ({m},), got {t.shape}')
        return t

    # ------------------------------------------------------------------ gait clock
    def phases(self, t) -> np.ndarray:
        """Central phases φ_i(t) = φ_i0 + f·t, (N, n_legs) rad; t (N,) s since reset."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        return central_phases(t, self.phase_offsets, self.config.gait_frequency)

    def reference_pose(self, t, command=None) -> np.ndarray:
        """q_ref(t), (N, n) rad: the standing pose, plus the foot lift when the TG is on.

        With the command-driven stride on, q_ref also depends on the command (N, 3)
        [v_x, v_y, ω_z] (None: zero command, i.e. stepping in place).
        """
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if self.stride is not None:
            cmd = (np.zeros((t.shape[0], 3)) if command is None
                   else np.asarray(command, dtype=np.float64).reshape(t.shape[0], 3))
            return self.q_ref + self.stride.offsets(self.phases(t), cmd)
        if self.tg_offsets is None:
            return np.broadcast_to(self.q_ref, (t.shape[0], self.n_joints))
        # q_ref + Σ_i s_i(φ_i)·δq_i, s_i = max(−sin φ_i, 0) during the planned swing
        return self.q_ref + swing_profile(self.phases(t)) @ self.tg_offsets

    # ------------------------------------------------------------------ observation
    def observation(self, state: RobotState, command, t, idx=None, *,
                    sin_cos: tuple[np.ndarray, np.ndarray] | None = None,
                    gravity_norm: np.ndarray | None = None) -> np.ndarray:
        """The observation of robots `idx` (all when None), (m, obs_dim) float32.

        state: RobotState of those m robots; command: (m, 3) [v_x m/s, v_y m/s, ω_z rad/s];
        t: (m,) s since the episode start (gait clock). Remembers q, q̇ for the history.
        sin_cos = (sin φ, cos φ) (m, n_legs) and gravity_norm = gravity_and_norm(base_quat)
        (m, 4) may be passed when the caller already has them (LocomotionEnv shares them with
        the costs). Layout: `sdac_ros.task.observation` (one slice per part, dims there).
        """
        m = state.num
        rows = self._rows(idx, m, 'state')
        command = np.asarray(command, dtype=np.float64)
        if command.shape != (m, 3):
            raise ValueError(f'command must have shape ({m}, 3), got {command.shape}')
        buf = self._buf if idx is None else np.zeros((m, self.obs_dim))
        c = self._s_cmd_v
        buf[:, c:c + 2] = command[:, :2]                                   # v_x, v_y (3)
        buf[:, self._s_cmd_w] = command[:, 2]                              # ω_z (3)
        # gravity (3): |q|²·R_wbᵀ·(0, 0, −1) / |q|²
        gn = gravity_and_norm(state.base_quat) if gravity_norm is None else gravity_norm
        np.divide(gn[:, :3], gn[:, 3:], out=buf[:, self._s_grav])
        buf[:, self._s_lin] = state.base_lin_vel                           # 3, base frame
        buf[:, self._s_ang] = state.base_ang_vel                           # 3, base frame
        buf[:, self._s_q] = state.joint_pos                                # n
        buf[:, self._s_qd] = state.joint_vel                               # n
        if sin_cos is None:
            phi = central_phases(self._times(t, m), self.phase_offsets,
                                 self.config.gait_frequency)
            sin_cos = (np.sin(phi), np.cos(phi))
        buf[:, self._s_sin], buf[:, self._s_cos] = sin_cos                 # n_legs each
        buf[:, self._s_hist] = self._hist[rows].reshape(m, -1)             # 6n
        if self.mirror is not None:   # the mirror image while sin φ_0 < 0: o' = S·o[P]
            flip = buf[:, self._s_sin.start] < 0.0
            if flip.any():
                P, S = self.mirror[0], self.mirror[1]
                buf[flip] = buf[flip][:, P] * S
        self._last_q[rows] = state.joint_pos
        self._last_qd[rows] = state.joint_vel
        self._last_cmd[rows] = command
        if self.attitude is not None or self.ankle is not None or self.placement is not None:
            # roll φ and pitch θ of R = R_z(ψ)·R_y(θ)·R_x(φ) from g_b = R_wbᵀ·(0, 0, −1) =
            # (sin θ, −sin φ·cos θ, −cos φ·cos θ); base-frame rates ω_x, ω_y
            g = gn[:, :3] / gn[:, 3:]
            w = np.asarray(state.base_ang_vel, dtype=np.float64)
            self._att[rows] = np.stack([np.arctan2(-g[:, 1], -g[:, 2]), w[:, 0],
                                        np.arcsin(np.clip(g[:, 0], -1.0, 1.0)), w[:, 1]], 1)
        if self.placement is not None:   # planned contact from the true (unmirrored) phases
            self._place[rows] = self.placement.offsets(state, sin_cos[0] <= 0.0,
                                                       self._att[rows, 0])
        return buf.astype(np.float32)

    def levelling(self, att: np.ndarray) -> np.ndarray:
        """Joint offsets (m, n) of the levelling term for att = (φ, ω_x, θ, ω_y) (m, 4):
        Δz_i = (k_φ·φ + k_φ̇·ω_x)·y_i − (k_θ·θ + k_θ̇·ω_y)·x_i per foot, through the per-metre
        lift offsets of each leg (linear in Δz, from the standing pose)."""
        J, xy, k = self.attitude
        roll = k[0] * att[:, 0] + k[1] * att[:, 1]
        pitch = k[2] * att[:, 2] + k[3] * att[:, 3]
        dz = roll[:, None] * xy[None, :, 1] - pitch[:, None] * xy[None, :, 0]   # (m, n_legs)
        return dz @ J

    def ankle_offsets(self, att: np.ndarray) -> np.ndarray:
        """Joint offsets (m, n) of the ankle term for att = (φ, ω_x, θ, ω_y) (m, 4): ankle
        joint j_i of leg i moves by s_i·(k_θ·θ + k_θ̇·ω_y), s_i = ±1 its axis along base +y,
        so the sole turns about +y by k_θ·θ + k_θ̇·ω_y."""
        idx, sign, k = self.ankle
        out = np.zeros((att.shape[0], self.n_joints))
        out[:, idx] = (k[0] * att[:, 2] + k[1] * att[:, 3])[:, None] * sign[None]
        return out

    def feedback(self, att: np.ndarray, rows=slice(None)) -> np.ndarray:
        """The reference's feedback (levelling, ankle and placement terms) for robots `rows`,
        joint offsets (m, n); att = (φ, ω_x, θ, ω_y) of those robots (m, 4). The placement
        term is the one computed at their last observation."""
        out = np.zeros((att.shape[0], self.n_joints))
        if self.placement is not None:
            out += self._place[rows]
        if self.attitude is not None:
            out += self.levelling(att)
        if self.ankle is not None:
            out += self.ankle_offsets(att)
        return out

    # ------------------------------------------------------------------ action
    def action_to_target(self, actions, t, idx=None, validate: bool = True) -> np.ndarray:
        """Joint targets q* for robots `idx` (all when None), (m, n) rad.

        a_f ← (1 − β)·a_f + β·a, q* = clip(q_ref(t) + a_f·(upper − lower), lower, upper), with
        a the policy's action (mapped back at a mirrored time) plus, when on, the levelling
        term in action units. actions: (m, n) in [−1, 1] (validated and clipped unless
        validate=False);
        t: (m,) s since the episode start, the time of the preceding `observation` call
        (used by the trajectory generator, whose command-driven stride uses that call's
        command, and by mirroring: an action at a mirrored time is mapped back, a = M(a')).
        """
        if idx is None:
            m = self.num
        else:
            sel = np.asarray(idx)
            m = int(sel.sum()) if sel.dtype == bool else int(sel.size)
        if validate:
            actions = check_actions(actions, m, self.n_joints)   # ValueError on shape/NaN/inf
        rows = self._rows(idx, m, 'actions')
        if self.mirror is not None:   # an action read in the mirrored frame: a = M(a')
            flip = self.mirrored(self._times(t, m))
            if flip.any():
                p, s = self.mirror[2], self.mirror[3]
                actions = np.array(actions, dtype=np.float64, copy=True)
                actions[flip] = actions[flip][:, p] * s
        if self.attitude is not None or self.ankle is not None or self.placement is not None:
            # the levelling, ankle and placement terms join the action before the filter
            actions = actions + self.feedback(self._att[rows], rows) / self.q_span
        beta = self.config.action_filter
        # a_f ← (1 − β)·a_f + β·a
        if idx is None:
            a_f = self._a_f
            a_f *= 1.0 - beta
            a_f += beta * actions
        else:
            a_f = (1.0 - beta) * self._a_f[rows] + beta * actions
            self._a_f[rows] = a_f
        if self.tg_offsets is None and self.stride is None:
            q_ref = self.q_ref
        else:   # the stride follows the command of the preceding observation call
            q_ref = self.reference_pose(self._times(t, m), self._last_cmd[rows])

        # q* = clip(q_ref + a_f·(upper − lower), lower, upper)
        target = a_f * self.q_span
        target += q_ref
        np.maximum(target, self.q_lower, out=target)            # clip to [lower, upper]
        np.minimum(target, self.q_upper, out=target)
        # history: shift older ← newest, then write (q* − q, q̇, q*) of this step
        if idx is None:
            h = self._hist
            h[:, :, 1:] = h[:, :, :-1]
            np.subtract(target, self._last_q, out=h[:, 0, 0])
            h[:, 1, 0] = self._last_qd
            h[:, 2, 0] = target
        else:
            h = self._hist[rows]
            h[:, :, 1:] = h[:, :, :-1].copy()
            h[:, 0, 0] = target - self._last_q[rows]
            h[:, 1, 0] = self._last_qd[rows]
            h[:, 2, 0] = target
            self._hist[rows] = h
        return target
