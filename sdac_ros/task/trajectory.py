"""Command-driven trajectory generator: a reference foot stride and lift on the gait clock.

An option of the task (`TaskConfig.stride_gain > 0` with `use_trajectory_generator`), off in
the paper. It is the policies-modulating-trajectory-generators idea (Iscen et al., 2018) in
its plainest form: the reference pose q_ref(t, command) already steps at roughly the
commanded speed, and the policy learns the residual a_f·(upper − lower) on top of it, exactly
as it does on the standing pose without it.

Foot reference of leg i, in the base frame relative to its standing position (base level at
`init_height`, joints at the standing pose), with φ_i the leg's central phase:

    Δx_i(φ_i) = A_i·cos φ_i,            A_i = g·(v_x^cmd − ω_z^cmd·y_i)·π / (2f)
    Δz_i(φ_i) = h·max(−sin φ_i, 0)

During the planned stance (sin φ_i > 0, φ_i ∈ (0, π), duration π/f) the foot sweeps from +A_i
to −A_i, i.e. backwards at the mean speed 2A_i·f/π = g·(v_x − ω_z·y_i): the body moves forward
at v_x and yaws at ω_z when the feet do not slip (y_i: lateral position of foot i). In the
swing half it is lifted by up to h and brought forward again. g (`stride_gain`) = 1 is the
kinematic value; slip makes the achieved speed lower.

Joint offsets come from inverse kinematics computed once at construction on a grid of
(Δx, Δz) per leg (MuJoCo on the robot's MJCF, Gauss-Newton on the foot site); at run time
they are read off by bilinear interpolation, vectorised over robots and legs.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ['StrideGenerator', 'posed_model', 'foot_ik', 'standing_feet']


class StrideGenerator:
    """q_ref(φ, command) − q_ref for a fleet of one robot kind: (N, n) joint offsets, rad.

    spec: RobotSpec (model, joints, foot sites, command ranges); gait_frequency: f, rad/s;
    lift: h, m; gain: g (> 0); nx, nz: grid points along Δx and Δz.
    """

    def __init__(self, spec, gait_frequency: float, lift: float, gain: float,
                 nx: int = 41, nz: int = 6) -> None:
        if gain <= 0.0:
            raise ValueError(f'stride gain must be > 0, got {gain}')
        if lift < 0.0:
            raise ValueError(f'foot lift must be >= 0, got {lift}')
        self.n_legs, self.n_joints = int(spec.n_legs), int(spec.n_joints)
        self.frequency, self.lift, self.gain = float(gait_frequency), float(lift), float(gain)
        self.foot_y = standing_feet(spec)[:, 1]                        # (n_legs,) m
        # largest |A_i| over the command ranges (corners of the v_x × ω_z box), + 10 %
        vx, wz = spec.command_ranges['vx'], spec.command_ranges['wz']
        amp = max(abs(self.amplitude_of(np.array([[v, 0.0, w]])).max())
                  for v in vx for w in wz)
        amp = max(1.1 * amp, 1e-3)
        self.dx = np.linspace(-amp, amp, nx)                            # (nx,) m
        self.dz = np.linspace(0.0, max(self.lift, 1e-6), nz)           # (nz,) m
        #: (n_legs, nx, nz, n) joint offsets that put foot i at (Δx, 0, Δz) from its stand
        self.table = _ik_table(spec, self.dx, self.dz)

    def amplitude_of(self, command: np.ndarray) -> np.ndarray:
        """A_i = g·(v_x − ω_z·y_i)·π/(2f), (N, n_legs) m, for commands (N, 3)."""
        command = np.asarray(command, dtype=np.float64)
        v = command[:, :1] - command[:, 2:3] * self.foot_y          # (N, n_legs) m/s
        return self.gain * v * (math.pi / (2.0 * self.frequency))

    def offsets(self, phases: np.ndarray, command: np.ndarray) -> np.ndarray:
        """Joint offsets (N, n) rad at phases (N, n_legs) rad and commands (N, 3)."""
        phases = np.asarray(phases, dtype=np.float64)
        x = self.amplitude_of(command) * np.cos(phases)                 # Δx_i, m
        z = self.lift * np.maximum(-np.sin(phases), 0.0)                # Δz_i, m
        # bilinear interpolation on the (Δx, Δz) grid, clamped to its edges
        fx = np.clip((x - self.dx[0]) / (self.dx[1] - self.dx[0]), 0.0, len(self.dx) - 1.0)
        fz = np.clip((z - self.dz[0]) / (self.dz[1] - self.dz[0]), 0.0, len(self.dz) - 1.0)
        ix = np.minimum(fx.astype(np.int64), len(self.dx) - 2)
        iz = np.minimum(fz.astype(np.int64), len(self.dz) - 2)
        wx, wz = (fx - ix)[..., None], (fz - iz)[..., None]
        leg = np.arange(self.n_legs)
        t = self.table
        q = ((1 - wx) * (1 - wz) * t[leg, ix, iz] + wx * (1 - wz) * t[leg, ix + 1, iz]
             + (1 - wx) * wz * t[leg, ix, iz + 1] + wx * wz * t[leg, ix + 1, iz + 1])
        return q.sum(axis=1)                                            # legs act on own joints


def posed_model(spec):
    """(model, data, place, jacobian) of the robot's MJCF: place(q) puts the base level at
    init_height with actuated joints q (passive joints coupled to them, e.g. Cassie's tarsus,
    follow: sim_bridge.couplings) and runs the kinematics; jacobian(jac) turns a full (r, nv)
    Jacobian into the (r, n) one w.r.t. the actuated joints, couplings included."""
    import mujoco

    from sim_bridge.couplings import JointCouplings

    mj = mujoco.MjModel.from_xml_path(str(spec.model_path))
    data = mujoco.MjData(mj)
    free = [j for j in range(mj.njnt) if mj.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE][0]
    a = mj.jnt_qposadr[free]
    joint_ids = [mj.joint(name).id for name in spec.joint_names]
    qadr, dofs = mj.jnt_qposadr[joint_ids], mj.jnt_dofadr[joint_ids]
    couplings = JointCouplings(mj, spec.joint_names)

    def place(q: np.ndarray) -> None:
        data.qpos[a:a + 7] = [0.0, 0.0, spec.init_height, 1.0, 0.0, 0.0, 0.0]
        data.qpos[qadr] = q
        couplings.apply(data.qpos, q)
        mujoco.mj_kinematics(mj, data)
        mujoco.mj_comPos(mj, data)

    def jacobian(jac: np.ndarray) -> np.ndarray:
        return couplings.jacobian(jac, dofs)

    return mj, data, place, jacobian


def foot_ik(model, sid: int, goal: np.ndarray, q0: np.ndarray, lower: np.ndarray,
            upper: np.ndarray, iterations: int, tol: float,
            damping: float | None = None) -> np.ndarray:
    """Joints q (n,) that put foot site `sid` at `goal` (world, m), from q0, inside the limits.

    Gauss-Newton on the site position, J the (3, n) world-frame Jacobian w.r.t. the actuated
    joints (passive joints coupled to them included): δq = pinv(J)·e (damping None) or
    damped least squares δq = Jᵀ(JJᵀ + μI)⁻¹·e (damping μ), clipped to [lower, upper],
    until ‖e‖ < tol or `iterations` steps.
    model: posed_model(spec).
    """
    import mujoco

    mj, data, place, jacobian = model
    jacp = np.zeros((3, mj.nv))
    q = np.array(q0, dtype=np.float64)
    for _ in range(iterations):
        place(q)
        err = goal - data.site_xpos[sid]
        if np.linalg.norm(err) < tol:
            break
        mujoco.mj_jacSite(mj, data, jacp, None, sid)
        J = jacobian(jacp)
        if damping is None:
            step = np.linalg.pinv(J) @ err
        else:
            step = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(3), err)
        q = np.clip(q + step, lower, upper)
    return q


def standing_feet(spec) -> np.ndarray:
    """Foot-site positions at the standing pose (base at x = y = 0, level), (n_legs, 3) m."""
    mj, data, place, _ = posed_model(spec)
    place(np.asarray(spec.default_q, dtype=np.float64))
    return np.array([data.site_xpos[mj.site(s).id].copy() for s in spec.foot_sites])


def _ik_table(spec, dxs: np.ndarray, dzs: np.ndarray, iterations: int = 60) -> np.ndarray:
    """Joint offsets moving each foot to stand + (Δx, 0, Δz): (n_legs, nx, nz, n) rad.

    Damped Gauss-Newton δq = Jᵀ(JJᵀ + μI)⁻¹·e on the foot site, J its (3, n) world-frame
    position Jacobian w.r.t. the actuated joints (columns of other legs are zero, so each
    offset lives on its own leg), kept inside the joint limits, warm-started along the grid.
    Unreachable points end near the nearest reachable pose: μ = 1e-4 keeps the steps bounded
    near the leg's singular (stretched) poses, where μ = 1e-6 once left Cassie's leg folded
    0.6 m from its goal at Δx = +18 cm.
    """
    model = posed_model(spec)
    mj, data, place, _ = model
    lower = np.asarray(spec.q_lower, dtype=np.float64)
    upper = np.asarray(spec.q_upper, dtype=np.float64)
    q_ref = np.asarray(spec.default_q, dtype=np.float64)
    n_legs, n = int(spec.n_legs), int(spec.n_joints)
    table = np.zeros((n_legs, len(dxs), len(dzs), n))
    order = np.argsort(np.abs(dxs), kind='stable')                     # outwards from Δx = 0
    for i, site in enumerate(spec.foot_sites):
        sid = mj.site(site).id
        place(q_ref)
        stand = data.site_xpos[sid].copy()
        for iz, dz in enumerate(dzs):
            warm = {}
            for ix in order:
                dx = dxs[ix]
                neighbour = ix + (1 if dx < 0 else -1)
                q0 = warm.get(neighbour, q_ref) if dx != 0 else q_ref
                goal = stand + np.array([dx, 0.0, dz])
                q = foot_ik(model, sid, goal, q0, lower, upper, iterations, tol=1e-7,
                            damping=1e-4)
                warm[ix] = q
                table[i, ix, iz] = q - q_ref
    table[np.abs(table) < 1e-9] = 0.0
    return table
