"""Command-driven trajectory generator (sdac_ros/task/trajectory.py): kinematics and wiring."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sdac_ros.task import LocomotionController, TaskConfig
from sdac_ros.task.trajectory import StrideGenerator
from sim_bridge.couplings import JointCouplings
from sim_bridge.robot import known_robots, load_robot

PI = math.pi


@pytest.fixture(scope='module', params=known_robots())
def spec(request):
    return load_robot(request.param)


def _feet(spec, q):
    """Foot-site positions (n_legs, 3) with the base level at init_height and joints q
    (passive joints coupled to them following, as in the simulator)."""
    mj = mujoco.MjModel.from_xml_path(str(spec.model_path))
    d = mujoco.MjData(mj)
    d.qpos[:7] = [0.0, 0.0, spec.init_height, 1.0, 0.0, 0.0, 0.0]
    for name, value in zip(spec.joint_names, q):
        d.qpos[mj.jnt_qposadr[mj.joint(name).id]] = value
    JointCouplings(mj, spec.joint_names).apply(d.qpos, np.asarray(q, dtype=np.float64))
    mujoco.mj_kinematics(mj, d)
    return np.array([d.site_xpos[mj.site(s).id].copy() for s in spec.foot_sites])


def test_stride_moves_the_feet_where_the_formula_says(spec):
    """Δx_i = A_i·cos φ, Δz_i = h·max(−sin φ, 0) at the feet, by forward kinematics."""
    f, h, g = 10.0, 0.04, 0.3
    gen = StrideGenerator(spec, f, h, g)
    stand = _feet(spec, spec.default_q)
    cmd = np.array([[0.8, 0.0, 0.3]])
    amp = gen.amplitude_of(cmd)[0]
    # A_i = g·(v_x − ω_z·y_i)·π/(2f), y_i the standing foot's lateral position
    np.testing.assert_allclose(amp, g * (0.8 - 0.3 * stand[:, 1]) * PI / (2 * f))
    for phi in (0.0, PI / 3, PI, 1.5 * PI):
        phases = np.full((1, spec.n_legs), phi)
        q = np.asarray(spec.default_q) + gen.offsets(phases, cmd)[0]
        moved = _feet(spec, q) - stand
        want_x = amp * math.cos(phi)
        want_z = h * max(-math.sin(phi), 0.0)
        # bilinear interpolation of an IK grid: a few mm at most on these small strides
        np.testing.assert_allclose(moved[:, 0], want_x, atol=4e-3)
        np.testing.assert_allclose(moved[:, 2], want_z, atol=4e-3)
        np.testing.assert_allclose(moved[:, 1], 0.0, atol=6e-3)


def test_zero_command_only_lifts_and_stance_legs_stand(spec):
    gen = StrideGenerator(spec, 10.0, 0.05, 0.5)
    # φ = π/2: stance (sin φ = 1) and cos φ = 0 → exactly the standing pose
    off = gen.offsets(np.full((2, spec.n_legs), PI / 2), np.array([[1.5, 0, 0.2], [0, 0, 0]]))
    np.testing.assert_allclose(off, 0.0, atol=1e-12)
    # zero command at the swing peak: the foot rises by h, no fore-aft move
    q = np.asarray(spec.default_q) + gen.offsets(np.full((1, spec.n_legs), 1.5 * PI),
                                                  np.zeros((1, 3)))[0]
    moved = _feet(spec, q) - _feet(spec, spec.default_q)
    np.testing.assert_allclose(moved[:, 2], 0.05, atol=2e-3)
    np.testing.assert_allclose(moved[:, 0], 0.0, atol=2e-3)


def test_controller_follows_the_observed_command(spec):
    """action_to_target uses the command of the preceding observation call."""
    from test_task import make_state

    cfg = TaskConfig(use_trajectory_generator=True, stride_gain=0.5)
    ctrl = LocomotionController(spec, num=2, config=cfg)
    assert ctrl.stride is not None and ctrl.tg_offsets is None
    state = make_state(num=2, n=spec.n_joints, n_legs=spec.n_legs)
    cmd = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    t = np.array([0.01, 0.01])
    ctrl.observation(state, cmd, t)
    tgt = ctrl.action_to_target(np.zeros((2, spec.n_joints)), t)
    want = ctrl.reference_pose(t, cmd)
    np.testing.assert_allclose(tgt, np.clip(want, spec.q_lower, spec.q_upper))
    assert not np.allclose(tgt[0], tgt[1])          # the stride differs with the command
    # the TG off (default) is the paper: q* = q_ref for zero actions whatever the command
    plain = LocomotionController(spec, num=2)
    plain.observation(state, cmd, t)
    np.testing.assert_array_equal(plain.action_to_target(np.zeros((2, spec.n_joints)), t),
                                  np.tile(spec.default_q, (2, 1)))


def test_stride_bad_settings(spec):
    with pytest.raises(ValueError, match='stride_gain'):
        TaskConfig(stride_gain=-0.1)
    with pytest.raises(ValueError, match='gain'):
        StrideGenerator(spec, 10.0, 0.05, 0.0)


def test_stride_table_converges_or_stops_near_the_reach(spec):
    """Each IK grid entry puts the foot within 1 mm of its goal where the goal is within
    reach (|Δx| ≤ 5 cm), and nowhere further from the goal than the standing foot is: with
    almost no damping (μ = 1e-6) the Cassie entry at Δx = +18 cm, Δz = 0 once left the leg
    folded 0.6 m away."""
    gen = StrideGenerator(spec, 10.0, 0.02, 1.0)
    stand = _feet(spec, spec.default_q)
    for ix, dx in enumerate(gen.dx):
        for iz, dz in enumerate(gen.dz):
            goal = stand + np.array([dx, 0.0, dz])
            q = np.asarray(spec.default_q) + gen.table[:, ix, iz].sum(axis=0)
            err = np.linalg.norm(_feet(spec, q) - goal, axis=1)
            start = np.linalg.norm(stand - goal, axis=1)
            assert np.all(err <= start + 1e-6), (dx, dz, err, start)
            if abs(dx) <= 0.05:
                assert np.all(err < 1e-3), (dx, dz, err)
