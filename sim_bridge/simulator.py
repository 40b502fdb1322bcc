"""A vectorised fleet of N simulated robots of one kind (MuJoCo), stepped at the control rate.

One control step = `spec.substeps` physics steps of `spec.timestep` (2 ms × 10 = 20 ms) with
the joint targets held constant: the PD runs at the physics rate inside MuJoCo (position
actuators, gain kp, bias −kp, joint damping kd, force-limited to the torque limit), so a
whole control step of one robot is a single native call.

Per robot the fleet keeps the MuJoCo full physics state (time, qpos, qvel, act, ...) in one
array `(N, nstate)`, the solver warm start and the sensor values of the last physics step.
Two stepping backends give the same physics (each is deterministic and independent of the
number of threads; they differ in the solver warm start, so trajectories differ slightly):

- 'rollout' (default): `mujoco.rollout` (native thread pool, one MjData per thread, state
  in/out as arrays); the solver warm start restarts from zero at each control step. A
  control step of a single robot does the same three MuJoCo calls itself (set the state,
  zero the warm start, mj_step): the same physics bit for bit, less overhead.
- 'loop': a Python loop over the robots, one `mj_step(model, data, substeps)` each, on
  `num_threads` Python threads (MuJoCo releases the GIL) with one MjData per thread; keeps
  the per-robot solver warm start across control steps.
`bench/bench_physics.py` measures both; 'rollout' used 4–8 % less CPU per control step on one
thread and scaled at least as well on two (Mini-Cheetah, Laikago, N = 32).

Foot contacts and actuator torques come from sensors that the fleet adds to the compiled model
(a contact sensor per foot geom against the world body, i.e. the ground, and an actuator-force
sensor per actuator), so the model files stay plain robot descriptions.

An optional torque on the base body (`Fleet.step(..., base_torque=)`, world axes, held for
the control step) is an external harness, e.g. the task's training assist
(TaskConfig.assist_gains); MuJoCo applies it as xfrc_applied.

Falls: after every control step a robot whose base z axis points down (angle to the world z
axis > 90°) or whose base is below `spec.fall_height` is marked `fallen` (latched until reset)
and is frozen: it is not stepped any more and its state (time included) stays constant.
Instability: a robot whose state becomes non-finite, absurdly fast, or that MuJoCo itself had
to reset (bad qpos/qvel/qacc warnings) is reset to its standing pose with a logging.warning,
and `unstable` flags it for that step.
"""
from __future__ import annotations

import logging
from concurrent.futures import ThreadPoolExecutor
import mujoco
import numpy as np

from sim_bridge.couplings import JointCouplings
from sim_bridge.robot import RobotSpec, load_robot, model_spec
from sim_bridge.state import RobotState

__all__ = ['Fleet', 'build_model', 'BACKENDS', 'SENSOR_PREFIX']

log = logging.getLogger(__name__)

BACKENDS = ('loop', 'rollout')
SENSOR_PREFIX = '_sdac_'  # names of the sensors the fleet adds to the model
_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS
_BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                 mujoco.mjtWarning.mjWARN_BADQACC)


def build_model(spec: RobotSpec) -> mujoco.MjModel:
    """Compile the robot's MJCF with the fleet's sensors appended.

    Added sensors (in this order, after the model's own sensors):
    per foot geom a contact sensor (data 'found', 1 value: number of contacts of that geom with
    geoms of the world body, i.e. the ground), and per actuator an actuator-force sensor
    (N·m for a hinge with gear 1).
    """
    mjs = model_spec(spec)     # the MJCF (with a robot variant's kp, see sim_bridge.robot)
    for leg, geom in zip(spec.leg_names, spec.foot_geoms):
        s = mjs.add_sensor()
        s.name = f'{SENSOR_PREFIX}contact_{leg}'
        s.type = mujoco.mjtSensor.mjSENS_CONTACT
        s.objtype, s.objname = mujoco.mjtObj.mjOBJ_GEOM, geom
        s.reftype, s.refname = mujoco.mjtObj.mjOBJ_BODY, 'world'
        s.intprm[:3] = [1, 0, 1]  # data = found (bit 0), no reduction, 1 slot
    for i, act in enumerate(mjs.actuators):
        if not act.name:
            act.name = f'{SENSOR_PREFIX}actuator_{i}'
        s = mjs.add_sensor()
        s.name = f'{SENSOR_PREFIX}torque_{i}'
        s.type = mujoco.mjtSensor.mjSENS_ACTUATORFRC
        s.objtype, s.objname = mujoco.mjtObj.mjOBJ_ACTUATOR, act.name
    return mjs.compile()


def _state_offset(model: mujoco.MjModel, component: mujoco.mjtState, spec: int) -> int:
    """Offset of one state component inside a state vector of signature `spec`."""
    lower = int(spec) & (int(component) - 1)  # components stored before it (lower bits)
    return mujoco.mj_stateSize(model, lower)


def _rotate_inverse_parts(w, x, y, z, vx, vy, vz):
    """The components of R(q)^T v, q = (w, x, y, z), v = (vx, vy, vz): floats or arrays.

    v' = v + w·t + u × t with t = 2·u × v and u = −(x, y, z), the vector part of the inverse
    rotation; written out per component (np.cross costs ~10× more at small N).
    """
    ux, uy, uz = -x, -y, -z
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return (vx + w * tx + (uy * tz - uz * ty),
            vy + w * ty + (uz * tx - ux * tz),
            vz + w * tz + (ux * ty - uy * tx))


def _rotate_inverse(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(quat)^T v for batches: quat (N, 4) (w, x, y, z), v (N, 3) → (N, 3).

    One robot (the bridge node, bench_task's N = 1 row) goes through Python floats: the same
    IEEE double operations in the same order, so bit for bit the batched result, at a third
    of the cost of ~30 ufunc calls on 1-element arrays.
    """
    if quat.shape[0] == 1:
        return np.array([_rotate_inverse_parts(*quat[0].tolist(), *v[0].tolist())])
    out = np.empty_like(v)
    out[:, 0], out[:, 1], out[:, 2] = _rotate_inverse_parts(
        quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3], v[:, 0], v[:, 1], v[:, 2])
    return out


class Fleet:
    """N robots of one RobotSpec, each in its own world, stepped together.

    Args:
        spec: the robot (a RobotSpec, or a robot name / YAML path for load_robot).
        num_envs: number of robots N.
        num_threads: native threads used for stepping (>= 1).
        seed: seed of the reset-noise generator (same seed → same trajectory, bit for bit).
        backend: 'rollout' (default) or 'loop' (see the module docstring).
        reset_noise: half-width of the uniform joint-angle noise added at reset, rad.
        max_abs_qvel: a |qvel| above this (rad/s or m/s) counts as an unstable state.
    """

    def __init__(self, spec: RobotSpec | str, num_envs: int = 1, num_threads: int = 1,
                 seed: int = 0, *, backend: str = 'rollout', reset_noise: float = 0.02,
                 max_abs_qvel: float = 1e3):
        if not isinstance(spec, RobotSpec):
            spec = load_robot(spec)
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or num_envs < 1:
            raise ValueError(f'num_envs must be an integer >= 1, got {num_envs!r}')
        if isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer)) \
                or num_threads < 1:
            raise ValueError(f'num_threads must be an integer >= 1, got {num_threads!r}')
        if backend not in BACKENDS:
            raise ValueError(f'backend must be one of {BACKENDS}, got {backend!r}')
        if not (np.isfinite(reset_noise) and reset_noise >= 0):
            raise ValueError(f'reset_noise must be >= 0, got {reset_noise!r}')
        self.spec = spec
        self.num_envs = N = int(num_envs)
        self.num_threads = int(num_threads)
        self.backend = backend
        self.reset_noise = float(reset_noise)
        self.max_abs_qvel = float(max_abs_qvel)
        self.model = m = build_model(spec)
        self._substeps = spec.substeps
        self._rng = np.random.default_rng(seed)

        # index arrays (precomputed once)
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in spec.joint_names]
        self._jq = np.array([m.jnt_qposadr[j] for j in jids])   # (n,) qpos address per joint
        self._jv = np.array([m.jnt_dofadr[j] for j in jids])    # (n,) qvel address per joint
        lo, hi = spec.q_lower.copy(), spec.q_upper.copy()
        lim = m.jnt_limited[jids].astype(bool)
        self._reset_lo = np.where(lim, np.maximum(lo, m.jnt_range[jids, 0]), lo)  # (n,)
        self._reset_hi = np.where(lim, np.minimum(hi, m.jnt_range[jids, 1]), hi)  # (n,)
        sid = {m.sensor(i).name: i for i in range(m.nsensor)}
        self._contact_adr = np.array(
            [m.sensor_adr[sid[f'{SENSOR_PREFIX}contact_{leg}']] for leg in spec.leg_names])
        self._torque_adr = np.array(
            [m.sensor_adr[sid[f'{SENSOR_PREFIX}torque_{i}']] for i in range(m.nu)])
        self._lo, self._hi = lo, hi
        self._base_bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, spec.base_body)
        if self._base_bid < 0:
            raise ValueError(f'{spec.name}: base body {spec.base_body!r} is not in the model')
        self._couplings = JointCouplings(m, spec.joint_names)  # e.g. Cassie's coupled tarsus

        # per-robot arrays
        self._nstate = mujoco.mj_stateSize(m, _FULL)
        self._S = np.zeros((N, self._nstate))                  # full physics state
        q0 = _state_offset(m, mujoco.mjtState.mjSTATE_QPOS, _FULL)
        v0 = _state_offset(m, mujoco.mjtState.mjSTATE_QVEL, _FULL)
        self._qpos = self._S[:, q0:q0 + m.nq]                  # views into _S
        self._qvel = self._S[:, v0:v0 + m.nv]
        self._time = self._S[:, 0]
        self._time_ro = self._time.view()
        self._time_ro.flags.writeable = False
        self._W = np.zeros((N, m.nv))                          # solver warm start (qacc)
        self._SD = np.zeros((N, m.nsensordata))                # sensors at the last step
        self._ctrl = np.tile(spec.default_q, (N, 1))           # (N, nu) current targets
        self.fallen = np.zeros(N, dtype=bool)
        self.unstable = np.zeros(N, dtype=bool)
        self._all = np.arange(N)

        # stepping resources: one MjData per thread
        self._datas = [mujoco.MjData(m) for _ in range(self.num_threads)]
        self._pool = (ThreadPoolExecutor(self.num_threads - 1, thread_name_prefix='fleet')
                      if backend == 'loop' and self.num_threads > 1 else None)
        self._rollout = None
        if backend == 'rollout':
            from mujoco import rollout
            self._rollout = rollout.Rollout(nthread=self.num_threads
                                            if self.num_threads > 1 else 0)
            self._models = [m] * N
            self._r_state = np.zeros((N, self._substeps, self._nstate))
            self._r_sens = np.zeros((N, self._substeps, m.nsensordata))
            self._r_ctrl = np.zeros((N, self._substeps, m.nu))
            self._r_s0 = np.zeros((N, self._nstate))
            # controls with the base torque: ctrl then xfrc_applied (nbody × 6) per substep
            self._x_spec = int(mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED)
            self._r_ctrlx = None            # (N, substeps, nu + 6·nbody), made on first use
        self._torque = np.zeros((N, 3))     # base torque of the current step, world axes, N m
        self.reset()

    # ------------------------------------------------------------------ properties
    @property
    def qpos(self) -> np.ndarray:
        """(N, nq) generalised positions (free joint first); a writable view of the state."""
        return self._qpos

    @property
    def qvel(self) -> np.ndarray:
        """(N, nv) generalised velocities; a writable view of the state."""
        return self._qvel

    @property
    def time(self) -> np.ndarray:
        """(N,) sim time since reset, s (frozen while fallen); read-only view."""
        return self._time_ro

    @property
    def q_target(self) -> np.ndarray:
        """(N, n) joint targets applied at the last step (after clipping), rad; a copy."""
        return self._ctrl.copy()

    # ------------------------------------------------------------------ reset / state
    def _env_ids(self, env_ids) -> np.ndarray:
        if env_ids is None:
            return self._all
        idx = np.asarray(env_ids)
        if idx.dtype == bool:
            if idx.shape != (self.num_envs,):
                raise ValueError(f'boolean env_ids must have shape ({self.num_envs},), '
                                 f'got {idx.shape}')
            return np.flatnonzero(idx)
        idx = idx.reshape(-1)
        if idx.size and (not np.issubdtype(idx.dtype, np.integer)
                         or idx.min() < 0 or idx.max() >= self.num_envs):
            raise ValueError(f'env_ids must be integers in [0, {self.num_envs}), got {env_ids!r}')
        return idx.astype(np.intp)

    def reset(self, env_ids=None, rng: np.random.Generator | None = None) -> None:
        """Put robots `env_ids` (default all) in the standing pose plus uniform joint noise.

        Base at (0, 0, init_height), upright, zero velocity, time 0; joints
        default_q + U(−ε, ε) (ε = reset_noise, clipped to the joint range); targets default_q;
        fallen cleared.
        The noise comes from `rng` if given, else from the fleet's seeded generator.
        """
        idx = self._env_ids(env_ids)
        if idx.size == 0:
            return
        m, spec = self.model, self.spec
        rng = self._rng if rng is None else rng
        noise = rng.uniform(-self.reset_noise, self.reset_noise, (idx.size, spec.n_joints))
        q = np.tile(m.qpos0, (idx.size, 1))                    # (k, nq) model's default pose
        q[:, 0:3] = (0.0, 0.0, spec.init_height)               # base position, m
        q[:, 3:7] = (1.0, 0.0, 0.0, 0.0)                       # base upright
        q[:, self._jq] = np.clip(spec.default_q + noise, self._reset_lo, self._reset_hi)
        self._couplings.apply(q, q[:, self._jq])               # passive joints follow
        self._S[idx] = 0.0
        self._qpos[idx] = q
        self._W[idx] = 0.0
        self._ctrl[idx] = spec.default_q
        self.fallen[idx] = False
        self._refresh_sensors(idx)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray, env_ids=None) -> None:
        """Overwrite qpos (k, nq) and qvel (k, nv) of robots `env_ids` (default all).

        Clears their fallen latch and warm start, keeps time and targets, and recomputes
        their contact and torque readings. Raises ValueError on wrong shapes or non-finite
        values.
        """
        idx = self._env_ids(env_ids)
        m = self.model
        qpos = np.asarray(qpos, dtype=np.float64)
        qvel = np.asarray(qvel, dtype=np.float64)
        if qpos.shape != (idx.size, m.nq) or qvel.shape != (idx.size, m.nv):
            raise ValueError(f'set_state: expected qpos ({idx.size}, {m.nq}) and qvel '
                             f'({idx.size}, {m.nv}), got {qpos.shape} and {qvel.shape}')
        if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel))):
            raise ValueError('set_state: qpos/qvel contain NaN or inf')
        self._qpos[idx] = qpos
        self._qvel[idx] = qvel
        self._W[idx] = 0.0
        self.fallen[idx] = False
        self._refresh_sensors(idx)

    def _refresh_sensors(self, idx: np.ndarray) -> None:
        """Sensor values (contacts, torques) of the current state, without stepping."""
        m, d = self.model, self._datas[0]
        for i in idx:
            mujoco.mj_setState(m, d, self._S[i], _FULL)
            d.ctrl[:] = self._ctrl[i]
            d.xfrc_applied[self._base_bid, 3:6] = 0.0
            mujoco.mj_forward(m, d)
            self._SD[i] = d.sensordata

    def state(self) -> RobotState:
        """The batched RobotState of all N robots (fresh arrays)."""
        qpos, qvel, sd = self._qpos, self._qvel, self._SD
        quat = qpos[:, 3:7].copy()
        return RobotState(
            base_pos=qpos[:, 0:3].copy(),
            base_quat=quat,
            base_lin_vel=_rotate_inverse(quat, qvel[:, 0:3]),  # world → base frame, m/s
            base_ang_vel=qvel[:, 3:6].copy(),                  # free joint: base frame, rad/s
            joint_pos=qpos.take(self._jq, axis=1),          # (take: fancy indexing, faster)
            joint_vel=qvel.take(self._jv, axis=1),
            joint_torque=sd.take(self._torque_adr, axis=1),
            foot_contact=sd.take(self._contact_adr, axis=1) > 0.5,
        )

    # ------------------------------------------------------------------ stepping
    def check_targets(self, q_target) -> np.ndarray:
        """q_target as a float64 (N, n) array; ValueError on a wrong shape or NaN/inf."""
        q = np.asarray(q_target, dtype=np.float64)
        shape = (self.num_envs, self.spec.n_joints)
        if q.shape != shape:
            raise ValueError(f'q_target must have shape {shape} (robots, joints), got {q.shape}')
        if not np.all(np.isfinite(q)):
            bad = np.flatnonzero(~np.all(np.isfinite(q), axis=1))
            raise ValueError(f'q_target contains NaN or inf (robots {bad.tolist()})')
        return q

    def step(self, q_target, validate: bool = True, base_torque=None) -> None:
        """One control step: substeps × timestep of physics towards constant joint targets.

        q_target: (N, n) joint targets, rad, clipped to [q_lower, q_upper]. Fallen robots are
        not stepped (their targets are ignored). validate=False skips `check_targets` for a
        caller whose targets are a finite float64 (N, n) array by construction (the task's
        `action_to_target` of validated actions).
        base_torque: (N, 3) torque on the base body in world axes, N m, held constant over
        the control step (an external harness), or None for none.
        """
        q = self.check_targets(q_target) if validate else q_target
        use_torque = base_torque is not None
        if use_torque:
            tau = np.asarray(base_torque, dtype=np.float64)
            if tau.shape != (self.num_envs, 3):
                raise ValueError(f'base_torque must have shape ({self.num_envs}, 3), '
                                 f'got {tau.shape}')
            if not np.all(np.isfinite(tau)):
                raise ValueError('base_torque contains NaN or inf')
            self._torque[:] = tau
        else:
            self._torque[:] = 0.0
        self.unstable[:] = False
        if not self.fallen.any():                # common case: every robot steps
            active = self._all
            np.clip(q, self._lo, self._hi, out=self._ctrl)      # targets inside the range
        else:
            active = np.flatnonzero(~self.fallen)
            if active.size == 0:
                return
            self._ctrl[active] = np.clip(q[active], self._lo, self._hi)
        if self.backend == 'loop':
            bad = self._step_loop(active)
        else:
            bad = self._step_rollout(active, use_torque)
        self._post_step(active, bad)

    def _run_chunk(self, d: mujoco.MjData, envs: np.ndarray, bad: np.ndarray) -> None:
        m, S, W, SD, ctrl, nsub = self.model, self._S, self._W, self._SD, self._ctrl, \
            self._substeps
        warn = d.warning
        for i in envs:
            mujoco.mj_setState(m, d, S[i], _FULL)
            d.qacc_warmstart[:] = W[i]
            d.ctrl[:] = ctrl[i]
            d.xfrc_applied[self._base_bid, 3:6] = self._torque[i]
            before = sum(warn[w].number for w in _BAD_WARNINGS)
            mujoco.mj_step(m, d, nsub)
            if sum(warn[w].number for w in _BAD_WARNINGS) != before:
                bad[i] = True
            mujoco.mj_getState(m, d, S[i], _FULL)
            W[i] = d.qacc_warmstart
            SD[i] = d.sensordata

    def _step_loop(self, active: np.ndarray) -> np.ndarray:
        bad = np.zeros(self.num_envs, dtype=bool)
        if self._pool is None or active.size < 2:
            self._run_chunk(self._datas[0], active, bad)
            return bad
        chunks = np.array_split(active, self.num_threads)
        futures = [self._pool.submit(self._run_chunk, d, c, bad)
                   for d, c in zip(self._datas[1:], chunks[1:])]
        self._run_chunk(self._datas[0], chunks[0], bad)
        for f in futures:
            f.result()
        return bad

    def _step_rollout(self, active: np.ndarray, use_torque: bool = False) -> np.ndarray:
        k = active.size
        if k == 1:
            return self._step_one_as_rollout(int(active[0]))
        st, sens, ctrl = self._r_state[:k], self._r_sens[:k], self._r_ctrl[:k]
        if k == self.num_envs:                   # every robot steps: no gather needed
            s0 = self._S
            ctrl[:] = self._ctrl[:, None, :]
        else:
            s0 = self._r_s0[:k]
            np.take(self._S, active, axis=0, out=s0)
            ctrl[:] = self._ctrl[active, None, :]
        spec = int(mujoco.mjtState.mjSTATE_CTRL)
        if use_torque:                           # ctrl, then xfrc_applied (zeros but the base)
            m = self.model
            if self._r_ctrlx is None:
                self._r_ctrlx = np.zeros((self.num_envs, self._substeps, m.nu + 6 * m.nbody))
            cx = self._r_ctrlx[:k]
            cx[:, :, :m.nu] = ctrl
            a = m.nu + 6 * self._base_bid + 3
            cx[:, :, a:a + 3] = self._torque[active, None, :]
            ctrl, spec = cx, self._x_spec
        # MuJoCo resets a bad state (time back to 0) and the rollout stops: time tells
        expected = s0[:, 0] + self._substeps * self.spec.timestep
        self._rollout.rollout(self._models[:k], self._datas, s0, ctrl, control_spec=spec,
                              nstep=self._substeps, state=st, sensordata=sens,
                              skip_checks=True)
        if k == self.num_envs:
            np.copyto(self._S, st[:, -1])
            np.copyto(self._SD, sens[:, -1])
        else:
            self._S[active] = st[:, -1]
            self._SD[active] = sens[:, -1]
        bad = np.zeros(self.num_envs, dtype=bool)
        bad[active] = np.abs(st[:, -1, 0] - expected) > 0.5 * self.spec.timestep
        return bad

    def _step_one_as_rollout(self, i: int) -> np.ndarray:
        """One robot's control step with `mujoco.rollout`'s physics, bit for bit, without it.

        A rollout sets the full state, starts the solver warm start from zero and runs
        `substeps` mj_step calls; a single `mj_step(model, data, substeps)` on one MjData does
        the same without the rollout call's overhead (copying every substep's state and
        sensors out): about 15–20 % less CPU per control step for one robot (the bridge
        node, a one-robot LocomotionEnv). test_simulator checks the equality.
        """
        m, d = self.model, self._datas[0]
        expected = self._S[i, 0] + self._substeps * self.spec.timestep
        mujoco.mj_setState(m, d, self._S[i], _FULL)
        d.qacc_warmstart[:] = 0.0
        d.ctrl[:] = self._ctrl[i]
        d.xfrc_applied[self._base_bid, 3:6] = self._torque[i]
        mujoco.mj_step(m, d, self._substeps)
        mujoco.mj_getState(m, d, self._S[i], _FULL)
        self._SD[i] = d.sensordata
        bad = np.zeros(self.num_envs, dtype=bool)
        # MuJoCo resets a bad state (time back to 0), as in the rollout path
        bad[i] = abs(self._S[i, 0] - expected) > 0.5 * self.spec.timestep
        return bad

    def _post_step(self, active: np.ndarray, bad: np.ndarray) -> None:
        everyone = active.size == self.num_envs
        S = self._S if everyone else self._S[active]
        qvel = self._qvel if everyone else self._qvel[active]
        # NaN/inf anywhere in the state, or |qvel| too large (NaN compares False, so the
        # finite test comes first); per robot only when the fleet-wide test fails
        if not (np.isfinite(S).all() and np.abs(qvel).max() <= self.max_abs_qvel):
            bad[active] |= (~np.isfinite(S).all(axis=1)
                            | (np.abs(qvel) > self.max_abs_qvel).any(axis=1))
        if bad.any():
            ids = np.flatnonzero(bad)
            log.warning('%s fleet: unstable physics (NaN/inf, |qvel| > %g or a MuJoCo bad-state '
                        'warning) in robot(s) %s; reset to the standing pose',
                        self.spec.name, self.max_abs_qvel, ids.tolist())
            self.reset(ids)
            self.unstable[ids] = True
            active = active[~bad[active]]
            everyone = False
        # fall test: base z axis points down (R[2, 2] = 1 − 2(x² + y²) < 0) or base too low
        qpos = self._qpos if everyone else self._qpos[active]
        up_z = 1.0 - 2.0 * (qpos[:, 4] ** 2 + qpos[:, 5] ** 2)
        fell = (up_z < 0.0) | (qpos[:, 2] < self.spec.fall_height)
        if everyone:
            self.fallen |= fell
        else:
            self.fallen[active] |= fell

    # ------------------------------------------------------------------ cleanup
    def close(self) -> None:
        """Stop the worker threads (the fleet cannot step afterwards)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        if self._rollout is not None:
            self._rollout.close()
            self._rollout = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def __repr__(self) -> str:
        return (f'Fleet({self.spec.name!r}, num_envs={self.num_envs}, '
                f'num_threads={self.num_threads}, backend={self.backend!r})')
