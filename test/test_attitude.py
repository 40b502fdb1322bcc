"""The reference's attitude feedback: the levelling term (TaskConfig.attitude_gains) and the
ankle term (TaskConfig.ankle_gains): their signs through the robot's kinematics, and what
they buy: the open-loop trot (Laikago) and stepping (Cassie) survive exploration noise."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from sdac_ros.task import LocomotionController, TaskConfig
from sdac_ros.task.env import LocomotionEnv
from sdac_ros.task.trajectory import posed_model
from sim_bridge.paths import robots_dir
from sim_bridge.robot import RobotConfigError, load_robot


def test_gains_are_validated():
    with pytest.raises(ValueError, match='attitude_gains'):
        TaskConfig(attitude_gains=(1.0, 0.0))
    with pytest.raises(ValueError, match='attitude_gains'):
        TaskConfig(attitude_gains=(1.0, 0.0, float('nan'), 0.0))
    spec = load_robot('laikago_kp200')
    assert LocomotionController(spec, 1, TaskConfig()).attitude is None


@pytest.mark.parametrize('robot,rtol', [('laikago_kp200', 0.15), ('mini_cheetah', 0.5)])
def test_levelling_lifts_the_high_side_and_lowers_the_low_side(robot, rtol):
    """Roll φ > 0 (left side up): the left feet come up and the right feet go down, by
    k_φ·φ·y_i; pitch θ > 0 (nose down): the front feet go down by k_θ·θ·x_i (forward
    kinematics of the offsets, within the linearisation: Mini-Cheetah's nearly straight
    standing legs extend less than the linear offset says)."""
    spec = load_robot(robot)
    k = 2.0
    ctrl = LocomotionController(spec, 1, TaskConfig(attitude_gains=(k, 0.0, k, 0.0)))
    mj, data, place, _ = posed_model(spec)
    sites = [mj.site(s).id for s in spec.foot_sites]

    def feet(q):
        place(q)
        return np.array([data.site_xpos[i].copy() for i in sites])

    q0 = np.asarray(spec.default_q, dtype=np.float64)
    stand = feet(q0)
    xy = stand[:, :2] - data.xpos[mj.body(spec.base_body).id][:2]
    for att, want in ((np.array([[0.05, 0.0, 0.0, 0.0]]), k * 0.05 * xy[:, 1]),
                      (np.array([[0.0, 0.0, 0.05, 0.0]]), -k * 0.05 * xy[:, 0])):
        dz = feet(q0 + ctrl.levelling(att)[0])[:, 2] - stand[:, 2]
        np.testing.assert_allclose(dz, want, rtol=rtol, atol=1e-3)
        assert np.all(np.sign(dz) == np.sign(want))


def test_levelling_reads_roll_and_pitch_from_the_observed_state():
    spec = load_robot('laikago_kp200')
    env = LocomotionEnv(spec, num_envs=1, config=TaskConfig(attitude_gains=(1.0, 0.1, 1.0, 0.1)))
    try:
        qpos, qvel = env.fleet.qpos.copy(), env.fleet.qvel.copy()
        roll, pitch = 0.1, -0.05   # R = R_y(θ)·R_x(φ)
        qy = np.array([math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0])
        qx = np.array([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])
        w1, v1 = qy[0], qy[1:]
        w2, v2 = qx[0], qx[1:]
        qpos[0, 3:7] = [w1 * w2 - v1 @ v2, *(w1 * v2 + w2 * v1 + np.cross(v1, v2))]
        qvel[0, 3:6] = [0.3, -0.2, 0.0]
        env.fleet.set_state(qpos, qvel)
        env.observe()
        np.testing.assert_allclose(env.controller._att[0], [roll, 0.3, pitch, -0.2], atol=1e-6)
    finally:
        env.close()


def _falls(robot: str, sigma: float, lift: float, n: int = 16, steps: int = 300,
           **feedback) -> float:
    """Fraction of n robots stepping in place open loop (reference lift `lift` m, zero
    command) under i.i.d. action noise a = tanh(σ·ε) that fall within `steps` control steps;
    `feedback`: attitude_gains / ankle_gains."""
    cfg = TaskConfig(use_trajectory_generator=True, foot_lift_height=lift,
                     resample_commands=False, fixed_command=(0.0, 0.0, 0.0), **feedback)
    env = LocomotionEnv(robot, num_envs=n, config=cfg, seed=0)
    rng = np.random.default_rng(0)
    fell = np.zeros(n, dtype=bool)
    try:
        for _ in range(steps):
            r = env.step(np.tanh(sigma * rng.standard_normal((n, env.act_dim))))
            fell |= r.info['fallen']
    finally:
        env.close()
    return float(fell.mean())


def test_levelling_lets_the_open_loop_trot_survive_exploration_noise():
    """Laikago (kp 200) trotting in place on the 5 cm reference lift under i.i.d. action
    noise σ = 0.05: nearly every robot rolls over without the term, few with it."""
    without = _falls('laikago_kp200', 0.05, 0.05, attitude_gains=(0.0, 0.0, 0.0, 0.0))
    with_ = _falls('laikago_kp200', 0.05, 0.05, attitude_gains=(3.0, 0.3, 3.0, 0.3))
    assert without >= 0.75 and with_ <= 0.25, (without, with_)


# ------------------------------------------------------------------ ankle term (Cassie)
def _variant(tmp_path, base: str, **fields) -> str:
    path = tmp_path / 'variant.yaml'
    path.write_text(yaml.safe_dump({'base': str(robots_dir() / f'{base}.yaml'), **fields}))
    return str(path)


def test_ankle_joints_are_checked_against_the_model(tmp_path):
    assert load_robot('cassie').ankle_joints == (4, 9)
    assert load_robot('laikago').ankle_joints is None
    for bad, match in ((['left_toe'], 'ankle_joints'),                        # count
                       (['left_toe', 'nose'], 'ankle_joints'),                # unknown
                       (['left_hip_roll', 'right_toe'], 'not the y axis'),    # about x
                       (['right_toe', 'left_toe'], 'does not move the foot')):  # other leg
        with pytest.raises(RobotConfigError, match=match):
            load_robot(_variant(tmp_path, 'cassie', ankle_joints=bad))


def test_ankle_gains_are_validated_and_need_robot_data():
    with pytest.raises(ValueError, match='ankle_gains'):
        TaskConfig(ankle_gains=(1.0,))
    with pytest.raises(ValueError, match='ankle_gains'):
        TaskConfig(ankle_gains=(0.0, float('inf')))
    with pytest.raises(ValueError, match='ankle_joints'):
        LocomotionController(load_robot('laikago_kp200'), 1, TaskConfig(ankle_gains=(0.0, 0.2)))
    spec = load_robot('cassie')
    assert LocomotionController(spec, 1, TaskConfig()).ankle is None


def test_ankle_term_turns_each_sole_about_base_y():
    """θ > 0 (nose down) with k_θ > 0: each sole turns by k_θ·θ about +y (toe down), read off
    the foot frames' forward kinematics; only the ankle joints move."""
    spec = load_robot('cassie')
    k = 0.5
    ctrl = LocomotionController(spec, 1, TaskConfig(ankle_gains=(k, 0.1)))
    att = np.array([[0.0, 0.0, 0.04, 0.3]])                 # θ = 0.04 rad, ω_y = 0.3 rad/s
    dq = ctrl.ankle_offsets(att)[0]
    assert np.count_nonzero(dq) == 2 and set(np.flatnonzero(dq)) == {4, 9}
    np.testing.assert_allclose(ctrl.feedback(att)[0], dq)   # levelling off: ankle only
    mj, data, place, _ = posed_model(spec)
    sites = [mj.site(s).id for s in spec.foot_sites]
    q0 = np.asarray(spec.default_q, dtype=np.float64)
    place(q0)
    before = [data.site_xmat[i].reshape(3, 3).copy() for i in sites]
    place(q0 + dq)
    for i, R0 in zip(sites, before):
        R = data.site_xmat[i].reshape(3, 3)
        rel = R @ R0.T                                       # world-frame rotation of the sole
        angle_y = math.atan2(rel[0, 2], rel[0, 0])           # R_y(δ)[0, 2] = sin δ
        assert angle_y == pytest.approx(k * 0.04 + 0.1 * 0.3, abs=1e-9)


def test_ankle_term_lets_cassie_step_under_exploration_noise():
    """Cassie stepping in place on the 1 cm reference lift under i.i.d. action noise
    σ = 0.02: most robots fall forwards or backwards without the term, few with it."""
    without = _falls('cassie', 0.02, 0.01, steps=500, ankle_gains=(0.0, 0.0))
    with_ = _falls('cassie', 0.02, 0.01, steps=500, ankle_gains=(-0.3, 0.2))
    assert without >= 0.4 and with_ <= 0.2, (without, with_)
