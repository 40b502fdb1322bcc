"""The levelling term of the reference (TaskConfig.attitude_gains): its sign through the
robot's kinematics, and what it buys: the open-loop trot survives exploration noise."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sdac_ros.task import LocomotionController, TaskConfig
from sdac_ros.task.env import LocomotionEnv
from sdac_ros.task.trajectory import posed_model
from sim_bridge.robot import load_robot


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


def _falls(gains, sigma=0.05, n=16, steps=300) -> float:
    cfg = TaskConfig(use_trajectory_generator=True, foot_lift_height=0.05,
                     resample_commands=False, fixed_command=(0.0, 0.0, 0.0),
                     attitude_gains=gains)
    env = LocomotionEnv('laikago_kp200', num_envs=n, config=cfg, seed=0)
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
    without, with_ = _falls((0.0, 0.0, 0.0, 0.0)), _falls((3.0, 0.3, 3.0, 0.3))
    assert without >= 0.75 and with_ <= 0.25, (without, with_)
