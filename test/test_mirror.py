"""Left/right mirroring (TaskConfig.mirror): robot data, index maps, and closed-loop symmetry.

The strongest check is the last one: robot B starts as the mirror image of robot A, half a
gait period later on its clock. With mirroring on, any policy then gets the same observation
on both, B applies the mirrored action, and MuJoCo keeps B the mirror image of A.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import yaml

from sdac_ros.task import LocomotionController, TaskConfig
from sim_bridge.paths import robots_dir
from sim_bridge.robot import RobotConfigError, load_robot
from sim_bridge.simulator import Fleet

ROBOTS = ('mini_cheetah', 'laikago_kp200', 'cassie')


def _variant(tmp_path, base: str, **fields) -> str:
    """A robot YAML `base: <base>` with `fields` overridden; returns its path."""
    path = tmp_path / 'variant.yaml'
    path.write_text(yaml.safe_dump({'base': str(robots_dir() / f'{base}.yaml'), **fields}))
    return str(path)


@pytest.mark.parametrize('robot', ROBOTS)
def test_mirror_maps_are_involutions(robot):
    spec = load_robot(robot)
    ctrl = LocomotionController(spec, 1, TaskConfig(mirror=True))
    P, S, p, s = ctrl.mirror
    assert np.array_equal(P[P], np.arange(ctrl.obs_dim)) and np.all(S * S[P] == 1.0)
    assert np.array_equal(p[p], np.arange(spec.n_joints)) and np.all(s * s[p] == 1.0)
    assert sorted(P.tolist()) == list(range(ctrl.obs_dim))


def test_wrong_mirror_sign_is_rejected(tmp_path):
    raw = yaml.safe_load((robots_dir() / 'laikago.yaml').read_text())['mirror']
    with pytest.raises(RobotConfigError, match='mirror.*axis'):
        load_robot(_variant(tmp_path, 'laikago', mirror={**raw, 'signs': [1] * 12}))
    joints = list(raw['joints'])
    joints[0], joints[3] = joints[3], joints[0]       # FR_hip → FR_hip: not a mirror image
    with pytest.raises(RobotConfigError, match='mirror'):
        load_robot(_variant(tmp_path, 'laikago', mirror={**raw, 'joints': joints}))
    with pytest.raises(RobotConfigError, match='involution'):
        load_robot(_variant(tmp_path, 'laikago', mirror={**raw, 'legs': ['FL', 'RR', 'RL',
                                                                         'FR']}))
    with pytest.raises(RobotConfigError, match='mirror'):
        load_robot(_variant(tmp_path, 'laikago', mirror={'joints': joints}))


def test_mirror_needs_robot_data(tmp_path):
    raw = yaml.safe_load((robots_dir() / 'laikago.yaml').read_text())
    raw.pop('mirror')
    raw['model'] = str(load_robot('laikago').model_path)
    path = tmp_path / 'plain.yaml'
    path.write_text(yaml.safe_dump(raw))
    spec = load_robot(str(path))
    assert spec.mirror is None
    LocomotionController(spec, 1, TaskConfig())                # off: fine without data
    with pytest.raises(ValueError, match='no `mirror`'):
        LocomotionController(spec, 1, TaskConfig(mirror=True))


def _reflect(model, spec, qpos: np.ndarray, qvel: np.ndarray):
    """The mirror image (y → −y) of a full MuJoCo state."""
    m = spec.mirror
    qa = np.array([model.jnt_qposadr[model.joint(j).id] for j in spec.joint_names])
    va = np.array([model.jnt_dofadr[model.joint(j).id] for j in spec.joint_names])
    q, v = qpos.copy(), qvel.copy()
    q[1] = -qpos[1]                                            # base y
    q[3:7] = qpos[3:7] * [1.0, -1.0, 1.0, -1.0]               # R' = F R F: (w, −x, y, −z)
    v[1] = -qvel[1]                                            # world linear velocity y
    v[3:6] = qvel[3:6] * [-1.0, 1.0, -1.0]                     # body angular velocity: −F ω
    q[qa] = m.signs * qpos[qa[m.joints]]
    v[va] = m.signs * qvel[va[m.joints]]
    return q, v


def _random_state(fleet, spec, rng):
    """A random, asymmetric full state near the standing pose (qpos, qvel)."""
    model = fleet.model
    q, v = fleet.qpos[0].copy(), fleet.qvel[0].copy()
    qa = np.array([model.jnt_qposadr[model.joint(j).id] for j in spec.joint_names])
    q[qa] = spec.default_q + rng.normal(0.0, 0.1, spec.n_joints)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    half = rng.uniform(0.0, 0.3)
    q[3:7] = [math.cos(half), *(math.sin(half) * axis)]
    v[:] = rng.normal(0.0, 0.5, v.shape)
    return q, v


@pytest.mark.parametrize('robot,lift,gains', [('laikago_kp200', 0.05, (3.0, 0.3, 3.0, 0.3)),
                                              ('cassie', 0.01, (0.0, 0.0, 0.0, 0.0)),
                                              ('mini_cheetah', 0.0, (1.0, 0.1, 0.0, 0.0))])
def test_mirror_image_gets_the_same_view_and_the_mirrored_action(robot, lift, gains):
    """Robot B is the mirror image of robot A, half a gait period later on its clock: the
    policy sees the same observation on both (history included) and B's joint targets are
    the mirror image of A's, whichever of the two is in its mirrored half."""
    spec = load_robot(robot)
    cfg = TaskConfig(mirror=True, use_trajectory_generator=lift > 0, foot_lift_height=lift,
                     attitude_gains=gains)
    fleet = Fleet(spec, num_envs=2)
    ctrl = LocomotionController(spec, 2, cfg)
    rng = np.random.default_rng(1)
    m = spec.mirror
    half_period = math.pi / cfg.gait_frequency
    cmd = np.array([[0.7, 0.2, 0.3], [0.7, -0.2, -0.3]])      # B's command mirrored
    flips = []
    try:
        for k in range(12):
            qA, vA = _random_state(fleet, spec, rng)
            qB, vB = _reflect(fleet.model, spec, qA, vA)
            fleet.set_state(np.stack([qA, qB]), np.stack([vA, vB]))
            t = np.array([0.013 + 0.05 * k, 0.013 + 0.05 * k + half_period])
            obs = ctrl.observation(fleet.state(), cmd, t)
            np.testing.assert_allclose(obs[1], obs[0], rtol=1e-5, atol=1e-5)
            flips.append(ctrl.mirrored(t))
            a = rng.uniform(-0.3, 0.3, spec.n_joints)
            target = ctrl.action_to_target(np.stack([a, a]), t)
            np.testing.assert_allclose(target[1], m.signs * target[0][m.joints], atol=1e-6)
    finally:
        fleet.close()
    flips = np.array(flips)
    assert np.all(flips[:, 0] != flips[:, 1]) and flips[:, 0].any() and not flips[:, 0].all()


@pytest.mark.parametrize('robot', ['laikago_kp200', 'cassie'])
def test_mirror_image_robot_follows_the_mirror_trajectory(robot):
    """Closed loop in MuJoCo, in the air (contacts would amplify the model's float-level
    asymmetry): any policy, with mirroring on, keeps B the mirror image of A."""
    spec = load_robot(robot)
    cfg = TaskConfig(mirror=True)
    fleet = Fleet(spec, num_envs=2)
    ctrl = LocomotionController(spec, 2, cfg)
    rng = np.random.default_rng(0)
    try:
        qA, vA = _random_state(fleet, spec, rng)
        qA[2] += 20.0                                          # far above the ground
        vA[:6] = 0.0
        qB, vB = _reflect(fleet.model, spec, qA, vA)
        fleet.set_state(np.stack([qA, qB]), np.stack([vA, vB]))
        cmd = np.array([[0.5, 0.0, 0.3], [0.5, 0.0, -0.3]])
        W = rng.normal(0.0, 0.02, (spec.n_joints, ctrl.obs_dim))
        t0 = np.array([0.013, 0.013 + math.pi / cfg.gait_frequency])
        for _ in range(25):
            t = t0 + fleet.time
            obs = ctrl.observation(fleet.state(), cmd, t)
            # within the model's float-level asymmetry (≈ 1e-5 per step, compounding)
            np.testing.assert_allclose(obs[1], obs[0], rtol=1e-2, atol=1e-2)
            a = np.tanh(W @ obs[0].astype(np.float64))
            fleet.step(ctrl.action_to_target(np.stack([a, a]), t))
        qr, _ = _reflect(fleet.model, spec, fleet.qpos[0], fleet.qvel[0])
        np.testing.assert_allclose(fleet.qpos[1], qr, atol=1e-2)
        assert np.abs(fleet.qpos[0, 7:] - qA[7:]).max() > 0.05       # the joints moved
    finally:
        fleet.close()


def test_mirrored_view_keeps_leg0_in_its_first_half_cycle():
    spec = load_robot('laikago_kp200')
    ctrl = LocomotionController(spec, 64, TaskConfig(mirror=True))
    fleet = Fleet(spec, num_envs=64)
    try:
        t = np.linspace(0.0, 2.0, 64)
        obs = ctrl.observation(fleet.state(), np.zeros((64, 3)), t)
    finally:
        fleet.close()
    sin0 = obs[:, ctrl.layout['phase'].start + 1]
    assert np.all(sin0 >= -1e-7)
    assert ctrl.mirrored(t).any()
    off = LocomotionController(spec, 64, TaskConfig())
    assert not off.mirrored(t).any()
