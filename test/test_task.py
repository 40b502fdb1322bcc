"""Locomotion task, pure parts: gait clock, reward, costs, observation, controller.

Numbers are computed by hand in the comments; constructed RobotStates, no simulator.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from sdac_ros.task import (COST_NAMES, LocomotionController, TaskConfig, central_phases, costs,
                           measured_contact, observation_dim, observation_layout,
                           planned_contact, reward, reward_terms)
from sim_bridge.robot import known_robots, load_robot
from sim_bridge.state import RobotState

PI = math.pi
TROT = np.array([0.0, PI, PI, 0.0])   # quadruped φ0 (FR, FL, RR, RL)


def make_state(num: int = 1, n: int = 12, n_legs: int = 4, **fields) -> RobotState:
    """A RobotState at rest, level, base at 0.4 m, all feet down; `fields` override."""
    base = dict(base_pos=np.tile([0.0, 0.0, 0.4], (num, 1)),
                base_quat=np.tile([1.0, 0.0, 0.0, 0.0], (num, 1)),
                base_lin_vel=np.zeros((num, 3)), base_ang_vel=np.zeros((num, 3)),
                joint_pos=np.zeros((num, n)), joint_vel=np.zeros((num, n)),
                joint_torque=np.zeros((num, n)), foot_contact=np.ones((num, n_legs), bool))
    base.update({k: np.asarray(v, dtype=base[k].dtype) for k, v in fields.items()})
    return RobotState(**base)


def quat_axis_angle(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    return np.r_[math.cos(angle / 2), math.sin(angle / 2) * axis]


# ---------------------------------------------------------------------------- gait clock
def test_gait_clock_known_times():
    f = 10.0
    # t = 0.1 s: φ = φ0 + 10·0.1 = {1, π+1, π+1, 1}
    phi = central_phases(np.array([0.1]), TROT, f)
    np.testing.assert_allclose(phi, [[1.0, PI + 1, PI + 1, 1.0]])
    # sin 1 = 0.84 > 0 → ξ = −1 (ground); sin(π+1) = −0.84 ≤ 0 → ξ = +1 (air)
    np.testing.assert_array_equal(planned_contact(phi), [[-1, 1, 1, -1]])
    # t = 0.5 s: φ = {5, π+5, π+5, 5}; sin 5 = −0.96 → air; sin(π+5) = +0.96 → ground
    phi = central_phases(np.array([0.5]), TROT, f)
    np.testing.assert_array_equal(planned_contact(phi), [[1, -1, -1, 1]])
    # batched times: (2,) → (2, 4); biped walk φ0 = {0, π} at t = π/20: φ = {π/2, 3π/2}
    phi = central_phases(np.array([PI / 20, 0.1]), np.array([0.0, PI]), f)
    assert phi.shape == (2, 2)
    np.testing.assert_array_equal(planned_contact(phi)[0], [-1, 1])
    # sin φ = 0 exactly counts as ξ = +1 (1[sin φ ≤ 0])
    np.testing.assert_array_equal(planned_contact(np.zeros((1, 1))), [[1.0]])
    np.testing.assert_array_equal(measured_contact(np.array([[True, False]])), [[-1.0, 1.0]])


# ---------------------------------------------------------------------------- reward
def test_reward_hand_computed():
    cfg = TaskConfig()
    n = 12
    tau, qd = np.zeros((1, n)), np.zeros((1, n))
    tau[0, :2], qd[0, :2] = [2.0, -3.0], [1.0, 2.0]
    s = make_state(base_lin_vel=[[0.5, 0.2, 0.7]], base_ang_vel=[[0.4, -0.3, 0.1]],
                   joint_torque=tau, joint_vel=qd)
    cmd = np.array([[1.0, 0.0, 0.3]])
    terms = reward_terms(s, cmd)
    # ‖(0.5−1, 0.2−0)‖² = 0.25 + 0.04 = 0.29  (v_z = 0.7 is ignored)
    assert terms['lin_vel'][0] == pytest.approx(0.29)
    # (0.1 − 0.3)² = 0.04  (ω_x, ω_y ignored)
    assert terms['ang_vel'][0] == pytest.approx(0.04)
    # |2·1| + |−3·2| = 8 W
    assert terms['power'][0] == pytest.approx(8.0)
    # R = −0.1·(0.29 + 0.04 + 1e-3·8) = −0.1·0.338 = −0.0338
    assert reward(s, cmd, cfg)[0] == pytest.approx(-0.0338)
    # perfect tracking, no power → 0
    assert reward(make_state(), np.zeros((1, 3)), cfg)[0] == 0.0


def test_reward_batched_shapes():
    s = make_state(num=5)
    assert reward(s, np.zeros((5, 3)), TaskConfig()).shape == (5,)


# ---------------------------------------------------------------------------- costs
def _costs(state, t, com_z, offsets=TROT):
    return costs(state, np.asarray(t, dtype=float), np.asarray(com_z, dtype=float), offsets,
                 math.radians(15.0), 0.3, TaskConfig())


def test_cost_names_and_limits():
    assert COST_NAMES == ('tilt', 'com_height', 'contact_timing')
    assert TaskConfig().cost_limits == (0.025, 0.025, 0.4)


def test_cost_tilt_and_com_height():
    # rows: level; 14° roll; 16° pitch; yaw 170° (level); upside down
    quats = [quat_axis_angle([1, 0, 0], 0.0), quat_axis_angle([1, 0, 0], math.radians(14)),
             quat_axis_angle([0, 1, 0], math.radians(16)),
             quat_axis_angle([0, 0, 1], math.radians(170)), quat_axis_angle([1, 0, 0], PI)]
    s = make_state(num=5, base_quat=quats)
    # t = π/20 → trot feet FR, RL planned down, FL, RR up
    c = _costs(s, np.full(5, PI / 20), [0.31, 0.30, 0.29, 0.5, 0.05])
    # C1: angle ≥ 15°: 0°, 14° → 0; 16°, 180° → 1; yaw does not tilt → 0
    np.testing.assert_array_equal(c[:, 0], [0, 0, 1, 0, 1])
    # C2: CoM ≤ 0.3 m: 0.31 → 0, 0.30 → 1 (≤), 0.29 → 1, 0.5 → 0, 0.05 → 1
    np.testing.assert_array_equal(c[:, 1], [0, 1, 1, 0, 1])
    # a non-unit quaternion gives the same tilt (2·q is the same rotation)
    s2 = make_state(num=1, base_quat=[2 * quat_axis_angle([0, 1, 0], math.radians(16))])
    assert _costs(s2, [0.0], [0.5])[0, 0] == 1.0


def test_cost_tilt_graded_surrogate():
    # ramp w = 10°: C1' = clip((θ − 5°)/10°, 0, 1); rows 0°, 4°, 7.5° roll, 12° pitch, 15°, 40°
    angles = [0.0, 4.0, 7.5, 12.0, 15.0, 40.0]
    axes = [[1, 0, 0], [1, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 1, 0]]
    quats = [quat_axis_angle(ax, math.radians(a)) for ax, a in zip(axes, angles)]
    s = make_state(num=6, base_quat=quats)
    cfg = TaskConfig(tilt_cost_ramp_deg=10.0)
    c = costs(s, np.zeros(6), np.full(6, 0.5), TROT, math.radians(15), 0.3, cfg)
    np.testing.assert_allclose(c[:, 0], [0.0, 0.0, 0.25, 0.7, 1.0, 1.0], atol=1e-9)
    # the surrogate bounds eq. 20's indicator from above, on a sweep of angles
    sweep = np.radians(np.linspace(0.0, 180.0, 721))
    s = make_state(num=sweep.size, base_quat=[quat_axis_angle([0, 1, 0], a) for a in sweep])

    def sweep_costs(config):
        return costs(s, np.zeros(sweep.size), np.full(sweep.size, 0.5), TROT,
                     math.radians(15), 0.3, config)

    with_ramp, plain = sweep_costs(cfg), sweep_costs(TaskConfig())
    graded, indicator = with_ramp[:, 0], plain[:, 0]
    assert np.all(graded >= indicator) and np.all((graded >= 0) & (graded <= 1))
    assert np.any((graded > 0) & (indicator == 0))
    # the other costs are untouched
    np.testing.assert_array_equal(with_ramp[:, 1:], plain[:, 1:])
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match='tilt_cost_ramp_deg'):
            TaskConfig(tilt_cost_ramp_deg=bad)
    # a ramp wider than the threshold would charge the upright robot: refused
    with pytest.raises(ValueError, match='wider than the tilt threshold 15'):
        sweep_costs(TaskConfig(tilt_cost_ramp_deg=16.0))


def test_cost_contact_timing_hand_computed():
    # t = π/20 s: φ = {π/2, 3π/2, 3π/2, π/2} → ξ = {−1, +1, +1, −1}
    contact = [[True, False, False, True],    # matches the plan: Σ(1 − 1)/8 = 0
               [True, True, True, True],      # all down: legs 1, 2 wrong: (2 + 2)/8 = 0.5
               [False, True, True, False],    # all inverted: 4·2/8 = 1
               [True, True, False, True]]     # one wrong: 2/8 = 0.25
    s = make_state(num=4, foot_contact=contact)
    c = _costs(s, np.full(4, PI / 20), np.full(4, 0.5))
    np.testing.assert_allclose(c[:, 2], [0.0, 0.5, 1.0, 0.25])
    # biped (n_legs = 2), φ0 = {0, π}: at t = π/20 ξ = {−1, +1}; both down: (0 + 2)/(2·2) = 0.5
    s = make_state(num=1, n=10, n_legs=2, foot_contact=[[True, True]])
    c = _costs(s, [PI / 20], [1.0], offsets=np.array([0.0, PI]))
    assert c[0, 2] == pytest.approx(0.5)


def test_cost_contact_timing_scripted_gait_period():
    """C3 over one gait period (2π/f = 0.628 s ≈ 31.4 steps of 0.02 s) of scripted contacts."""
    f, dt = 10.0, 0.02
    times = dt * np.arange(33) + 0.005          # 0.005 … 0.645 s, avoids sin φ = 0 exactly
    sin_phi = np.sin(TROT[None, :] + f * times[:, None])
    planned_down = sin_phi > 0                  # ξ = −1 where sin φ > 0
    n = len(times)
    s_follow = make_state(num=n, foot_contact=planned_down)
    s_stand = make_state(num=n, foot_contact=np.ones((n, 4), bool))
    s_hop = make_state(num=n, foot_contact=np.zeros((n, 4), bool))
    # a foot that follows the plan but one step late on leg FR
    late = planned_down.copy()
    late[1:, 0] = planned_down[:-1, 0]
    s_late = make_state(num=n, foot_contact=late)
    c_follow = _costs(s_follow, times, np.ones(n))[:, 2]
    c_stand = _costs(s_stand, times, np.ones(n))[:, 2]
    c_hop = _costs(s_hop, times, np.ones(n))[:, 2]
    c_late = _costs(s_late, times, np.ones(n))[:, 2]
    # following the clock: 0 at every step
    np.testing.assert_array_equal(c_follow, 0.0)
    # trot: at any time exactly 2 of 4 legs are planned in the air → standing costs 2·2/8 = 0.5
    np.testing.assert_allclose(c_stand, 0.5)
    # never touching the ground: 2 legs planned down are wrong → 0.5 as well
    np.testing.assert_allclose(c_hop, 0.5)
    # one step late on one leg: wrong (cost 1/4) exactly at the steps where FR switches
    switches = np.flatnonzero(planned_down[1:, 0] != planned_down[:-1, 0]) + 1
    expected = np.zeros(n)
    expected[switches] = 0.25
    np.testing.assert_allclose(c_late, expected)
    # FR (φ0 = 0) lifts at φ = π (t = 0.314 s, step 16) and lands at 2π (0.628 s, step 32)
    np.testing.assert_array_equal(switches, [16, 32])


# ---------------------------------------------------------------------------- observation
@pytest.mark.parametrize('n, n_legs, dim', [(12, 4, 119), (10, 2, 99)])
def test_observation_dim(n, n_legs, dim):
    assert observation_dim(n, n_legs) == dim
    layout = observation_layout(n, n_legs)
    assert list(layout)[0] == 'command_lin_vel' and list(layout)[-1] == 'hist_joint_target'
    assert sum(s.stop - s.start for s in layout.values()) == dim
    assert layout['hist_joint_target'].stop == dim


@pytest.fixture(scope='module', params=known_robots())
def spec(request):
    return load_robot(request.param)


def test_observation_layout_known_values(spec):
    n, L = spec.n_joints, spec.n_legs
    ctrl = LocomotionController(spec, num=2)
    assert ctrl.obs_dim == (119 if n == 12 else observation_dim(n, L))
    lo = ctrl.layout
    q = np.arange(n, dtype=float)[None].repeat(2, 0) * 0.01
    qd = -np.arange(n, dtype=float)[None].repeat(2, 0)
    # robot 0: rolled +90° about x (gravity → (0, −1, 0) in the base); robot 1: yawed 90°
    quats = [quat_axis_angle([1, 0, 0], PI / 2), quat_axis_angle([0, 0, 1], PI / 2)]
    s = make_state(num=2, n=n, n_legs=L, base_quat=quats,
                   base_lin_vel=[[0.1, 0.2, 0.3]] * 2, base_ang_vel=[[0.4, 0.5, 0.6]] * 2,
                   joint_pos=q, joint_vel=qd)
    cmd = np.array([[1.5, 0.0, -0.25], [0.5, 0.1, 0.2]])
    t = np.array([0.0, PI / 20])
    obs = ctrl.observation(s, cmd, t)
    assert obs.shape == (2, ctrl.obs_dim) and obs.dtype == np.float32
    np.testing.assert_allclose(obs[:, lo['command_lin_vel']], [[1.5, 0, 0], [0.5, 0.1, 0]])
    np.testing.assert_allclose(obs[:, lo['command_ang_vel']], [[0, 0, -0.25], [0, 0, 0.2]])
    # Rx(90°)ᵀ·(0, 0, −1) = (0, −1, 0); a pure yaw leaves (0, 0, −1)
    np.testing.assert_allclose(obs[:, lo['gravity']], [[0, -1, 0], [0, 0, -1]], atol=1e-6)
    np.testing.assert_allclose(obs[:, lo['base_lin_vel']], [[0.1, 0.2, 0.3]] * 2, rtol=1e-6)
    np.testing.assert_allclose(obs[:, lo['base_ang_vel']], [[0.4, 0.5, 0.6]] * 2, rtol=1e-6)
    np.testing.assert_allclose(obs[:, lo['joint_pos']], q, rtol=1e-6)
    np.testing.assert_allclose(obs[:, lo['joint_vel']], qd, rtol=1e-6)
    # phase (cos φ_i, sin φ_i) leg after leg; robot 1 at t = π/20: φ_i = φ_i0 + π/2
    phi = spec.gait_phase_offsets + np.array([[0.0], [PI / 2]])
    expected = np.stack([np.cos(phi), np.sin(phi)], axis=-1).reshape(2, 2 * L)
    np.testing.assert_allclose(obs[:, lo['phase']], expected, atol=1e-6)
    # history is zero before any action
    assert not obs[:, lo['hist_joint_err'].start:].any()


def test_history_and_action_filter(spec):
    n, L = spec.n_joints, spec.n_legs
    ctrl = LocomotionController(spec, num=1)
    span = spec.q_upper - spec.q_lower
    lo = ctrl.layout
    q1 = np.asarray(spec.default_q)[None]
    s1 = make_state(n=n, n_legs=L, joint_pos=q1, joint_vel=np.full((1, n), 0.5))
    ctrl.observation(s1, np.zeros((1, 3)), [0.0])
    a = np.full((1, n), 0.4)
    # a_f = 0.75·0 + 0.25·0.4 = 0.1; q* = clip(q_ref + 0.1·span)
    t1 = ctrl.action_to_target(a, [0.0])
    np.testing.assert_allclose(
        t1, np.clip(spec.default_q + 0.1 * span, spec.q_lower, spec.q_upper)[None])
    s2 = make_state(n=n, n_legs=L, joint_pos=q1 + 0.01, joint_vel=np.full((1, n), -0.5))
    obs2 = ctrl.observation(s2, np.zeros((1, 3)), [0.02])
    # a_f = 0.75·0.1 + 0.25·0.4 = 0.175
    t2 = ctrl.action_to_target(a, [0.02])
    np.testing.assert_allclose(
        t2, np.clip(spec.default_q + 0.175 * span, spec.q_lower, spec.q_upper)[None])
    obs3 = ctrl.observation(s2, np.zeros((1, 3)), [0.04])

    def part(obs, name, k):  # k-th newest history entry of a part
        sl = lo[name]
        return obs[0, sl.start + k * n:sl.start + (k + 1) * n]

    # after one action: newest = (q*₁ − q₁, q̇₁, q*₁), older = 0
    np.testing.assert_allclose(part(obs2, 'hist_joint_err', 0), (t1 - q1)[0], atol=1e-6)
    np.testing.assert_allclose(part(obs2, 'hist_joint_vel', 0), 0.5)
    np.testing.assert_allclose(part(obs2, 'hist_joint_target', 0), t1[0], atol=1e-6)
    assert not part(obs2, 'hist_joint_target', 1).any()
    # after two actions: newest = step 2, older = step 1
    np.testing.assert_allclose(part(obs3, 'hist_joint_err', 0), (t2 - q1 - 0.01)[0], atol=1e-6)
    np.testing.assert_allclose(part(obs3, 'hist_joint_vel', 0), -0.5)
    np.testing.assert_allclose(part(obs3, 'hist_joint_vel', 1), 0.5)
    np.testing.assert_allclose(part(obs3, 'hist_joint_target', 1), t1[0], atol=1e-6)
    # reset zeroes filter and history: the next target is q_ref + 0.25·a·span again
    ctrl.reset()
    assert not ctrl.observation(s2, np.zeros((1, 3)), [0.0])[0, lo['hist_joint_err'].start:].any()
    np.testing.assert_allclose(ctrl.action_to_target(a, [0.0]), t1)


def test_action_targets_clipped_and_subset(spec):
    ctrl = LocomotionController(spec, num=3)
    ctrl.observation(make_state(num=3, n=spec.n_joints, n_legs=spec.n_legs),
                     np.zeros((3, 3)), np.zeros(3))
    for _ in range(40):   # a_f → ±1: q_ref ± span is clipped to the bounds
        tgt = ctrl.action_to_target(np.array([[1.0], [-1.0], [0.0]]).repeat(spec.n_joints, 1),
                                    np.zeros(3))
    np.testing.assert_allclose(tgt[0], spec.q_upper)
    np.testing.assert_allclose(tgt[1], spec.q_lower)
    np.testing.assert_allclose(tgt[2], spec.default_q)
    # a subset of robots: only robot 1 is reset
    ctrl.reset([1])
    tgt = ctrl.action_to_target(np.zeros((1, spec.n_joints)), [0.0], idx=[1])
    np.testing.assert_allclose(tgt[0], spec.default_q)


def test_trajectory_generator_switch(spec):
    n = spec.n_joints
    off = LocomotionController(spec, num=2)
    on = LocomotionController(spec, num=2, config=TaskConfig(use_trajectory_generator=True))
    a = np.zeros((2, n))
    # t = π/20 and 3π/20... any time: off gives exactly q_ref
    for t in (np.array([0.0, 0.1]), np.array([PI / 20, 3 * PI / 20])):
        np.testing.assert_array_equal(off.action_to_target(a, t), np.tile(spec.default_q, (2, 1)))
    # on, at t = π/20 legs with ξ = −1 (sin φ > 0) are at q_ref, swing legs are offset
    phi = spec.gait_phase_offsets + PI / 2
    tgt = on.action_to_target(a[:1], [PI / 20], idx=[0])[0]
    for leg in range(spec.n_legs):
        moved = np.abs(on.tg_offsets[leg]) > 0
        assert moved.any()
        if math.sin(phi[leg]) > 0:
            np.testing.assert_allclose(tgt[moved], spec.default_q[moved], atol=1e-12)
        else:
            np.testing.assert_allclose(tgt[moved], np.clip(
                spec.default_q + on.tg_offsets[leg], spec.q_lower, spec.q_upper)[moved])


def test_controller_bad_input(spec):
    ctrl = LocomotionController(spec, num=2)
    n = spec.n_joints
    with pytest.raises(ValueError, match='shape'):
        ctrl.action_to_target(np.zeros((2, n + 1)), np.zeros(2))
    with pytest.raises(ValueError, match='NaN'):
        ctrl.action_to_target(np.full((2, n), np.nan), np.zeros(2))
    with pytest.raises(ValueError, match='command'):
        ctrl.observation(make_state(num=2, n=n, n_legs=spec.n_legs), np.zeros((2, 2)),
                         np.zeros(2))
    with pytest.raises(ValueError, match='robots'):
        ctrl.observation(make_state(num=3, n=n, n_legs=spec.n_legs), np.zeros((3, 3)),
                         np.zeros(3))
    with pytest.raises(ValueError):
        TaskConfig(action_filter=0.0)
