"""The vectorised MuJoCo fleet; parametrised over every robot and both stepping backends."""
from __future__ import annotations

import dataclasses
import logging
import math

import mujoco
import numpy as np
import pytest

from sim_bridge.robot import UnknownRobotError, known_robots, load_robot
from sim_bridge.simulator import BACKENDS, Fleet
from sim_bridge.state import RobotState

ROBOTS = known_robots()


def _stand(fleet: Fleet) -> np.ndarray:
    return np.tile(fleet.spec.default_q, (fleet.num_envs, 1))


def _tilt(quat: np.ndarray) -> np.ndarray:
    """Angle between the base z axis and the world z axis, rad; quat (N, 4) (w, x, y, z)."""
    return np.arccos(np.clip(1 - 2 * (quat[:, 1] ** 2 + quat[:, 2] ** 2), -1, 1))


def _snapshot(fleet: Fleet) -> dict:
    s = fleet.state()
    out = {k: v.copy() for k, v in s.__dict__.items()}
    out['time'] = fleet.time.copy()
    return out


@pytest.mark.parametrize('name', ROBOTS)
def test_stands_10_s(name):
    """Under PD at the default pose each robot stands 10 s (500 control steps)."""
    fleet = Fleet(name, num_envs=2, seed=1)
    spec = fleet.spec
    target = _stand(fleet)
    max_tilt = 0.0
    for _ in range(500):
        fleet.step(target)
        max_tilt = max(max_tilt, float(_tilt(fleet.qpos[:, 3:7]).max()))
    s = fleet.state()
    assert not fleet.fallen.any() and not fleet.unstable.any()
    assert max_tilt < spec.tilt_threshold
    assert np.all(s.base_pos[:, 2] > spec.fall_height + 0.05)
    assert np.all(s.foot_contact)
    np.testing.assert_allclose(fleet.time, 500 * spec.substeps * spec.timestep)
    assert np.abs(s.base_lin_vel).max() < 0.05 and np.abs(s.joint_vel).max() < 0.5
    assert isinstance(s, RobotState) and s.joint_pos.shape == (2, spec.n_joints)


@pytest.mark.parametrize('backend', BACKENDS)
@pytest.mark.parametrize('name', ROBOTS)
def test_pushed_over_falls_and_freezes(name, backend):
    fleet = Fleet(name, num_envs=2, seed=0, backend=backend)
    qpos, qvel = fleet.qpos.copy(), fleet.qvel.copy()
    roll = math.radians(120)                     # base rolled 120° about x
    qpos[1, 3:7] = (math.cos(roll / 2), math.sin(roll / 2), 0, 0)
    fleet.set_state(qpos, qvel)
    target = _stand(fleet)
    fleet.step(target)
    assert fleet.fallen.tolist() == [False, True]
    frozen = _snapshot(fleet)
    for _ in range(5):
        fleet.step(target + 0.1)                 # targets for a fallen robot are ignored
        now = _snapshot(fleet)
        for k, v in frozen.items():
            np.testing.assert_array_equal(now[k][1], v[1], err_msg=k)
    assert fleet.fallen.tolist() == [False, True]   # latched
    assert fleet.time[0] > fleet.time[1]             # the standing robot keeps going
    fleet.reset([1])
    assert not fleet.fallen.any() and fleet.time[1] == 0.0
    fleet.step(target)
    assert not fleet.fallen.any()


@pytest.mark.parametrize('name', ROBOTS)
def test_low_base_counts_as_fall(name):
    """An upright robot whose base is below fall_height counts as fallen (the height test)."""
    spec = load_robot(name)
    high = dataclasses.replace(spec, fall_height=spec.init_height + 1.0)  # every base is low
    fleet = Fleet(high, num_envs=2, seed=0)
    qpos = fleet.qpos.copy()
    qpos[1, 2] += 2.0                             # robot 1 starts above the fall height
    fleet.set_state(qpos, np.zeros_like(fleet.qvel))
    fleet.step(_stand(fleet))
    assert fleet.fallen.tolist() == [True, False]
    assert _tilt(fleet.qpos[:1, 3:7])[0] < spec.tilt_threshold  # upright, yet fallen


@pytest.mark.parametrize('name', ROBOTS)
def test_contacts_standing_and_lifted(name):
    fleet = Fleet(name, num_envs=2, seed=0)
    target = _stand(fleet)
    for _ in range(25):
        fleet.step(target)
    assert fleet.state().foot_contact.all()
    qpos, qvel = fleet.qpos.copy(), np.zeros_like(fleet.qvel)
    qpos[1, 2] += 0.5                             # lift robot 1 half a metre
    fleet.set_state(qpos, qvel)
    c = fleet.state().foot_contact
    assert c[0].all() and not c[1].any()
    fleet.step(target)                            # 20 ms of free fall: still in the air
    c = fleet.state().foot_contact
    assert c[0].all() and not c[1].any()


@pytest.mark.parametrize('backend', BACKENDS)
@pytest.mark.parametrize('name', ROBOTS)
def test_same_seed_same_trajectory(name, backend):
    def run(threads: int, seed: int) -> list[dict]:
        fleet = Fleet(name, num_envs=3, num_threads=threads, seed=seed, backend=backend)
        spec = fleet.spec
        rng = np.random.default_rng(7)
        out = []
        for t in range(30):
            a = rng.uniform(-1, 1, (3, spec.n_joints))
            fleet.step(spec.default_q + 0.2 * a * (spec.q_upper - spec.q_lower))
            if t == 15:
                fleet.reset([0])
            out.append(_snapshot(fleet))
        fleet.close()
        return out

    a, b, c = run(1, 3), run(1, 3), run(2, 3)
    for x, y, z in zip(a, b, c):
        for k in x:
            np.testing.assert_array_equal(x[k], y[k], err_msg=k)
            np.testing.assert_array_equal(x[k], z[k], err_msg=f'{k} (2 threads)')
    d = run(1, 4)
    assert not np.array_equal(a[0]['joint_pos'], d[0]['joint_pos'])  # another seed differs


@pytest.mark.parametrize('name', ROBOTS)
def test_reset_noise_is_small_and_seeded(name):
    f1, f2 = Fleet(name, num_envs=4, seed=5), Fleet(name, num_envs=4, seed=5)
    s1, s2 = f1.state(), f2.state()
    np.testing.assert_array_equal(s1.joint_pos, s2.joint_pos)
    dev = np.abs(s1.joint_pos - f1.spec.default_q)
    assert dev.max() <= f1.reset_noise + 1e-12 and dev.max() > 0
    assert np.all(s1.base_pos[:, 2] == f1.spec.init_height) and np.all(f1.time == 0)
    rng = np.random.default_rng(0)
    f1.reset([2], rng=rng)
    f2.reset([2], rng=np.random.default_rng(0))
    np.testing.assert_array_equal(f1.qpos, f2.qpos)


@pytest.mark.parametrize('name', ROBOTS)
def test_bad_targets_raise(name):
    fleet = Fleet(name, num_envs=2, seed=0)
    n = fleet.spec.n_joints
    good = _stand(fleet)
    for bad in (good[0], good[:, :-1], np.zeros((3, n)), good[None]):
        with pytest.raises(ValueError, match='shape'):
            fleet.step(bad)
    for v in (np.nan, np.inf, -np.inf):
        t = good.copy()
        t[1, 0] = v
        with pytest.raises(ValueError, match='NaN or inf'):
            fleet.step(t)
    with pytest.raises(ValueError):
        fleet.set_state(fleet.qpos[:, :-1], fleet.qvel)
    with pytest.raises(ValueError):
        q = fleet.qpos.copy()
        q[0, 0] = np.nan
        fleet.set_state(q, fleet.qvel)
    with pytest.raises(ValueError):
        fleet.reset([5])
    np.testing.assert_array_equal(fleet.time, 0.0)  # nothing was stepped


def test_unknown_robot_and_bad_args():
    with pytest.raises(UnknownRobotError, match='known robots'):
        Fleet('no_such_robot')
    for kw in ({'num_envs': 0}, {'num_threads': 0}, {'backend': 'gpu'}):
        with pytest.raises(ValueError):
            Fleet(ROBOTS[0], **kw)


@pytest.mark.parametrize('name', ROBOTS)
def test_targets_clipped_to_range(name):
    fleet = Fleet(name, num_envs=1, seed=0)
    spec = fleet.spec
    fleet.step(np.tile(spec.q_upper + 10.0, (1, 1)))
    np.testing.assert_array_equal(fleet.q_target[0], spec.q_upper)
    fleet.reset()
    fleet.step(np.tile(spec.q_lower - 10.0, (1, 1)))
    np.testing.assert_array_equal(fleet.q_target[0], spec.q_lower)


@pytest.mark.parametrize('backend', BACKENDS)
@pytest.mark.parametrize('name', ROBOTS)
def test_nan_in_qvel_resets_with_warning(name, backend, caplog):
    fleet = Fleet(name, num_envs=3, seed=0, backend=backend)
    target = _stand(fleet)
    for _ in range(3):
        fleet.step(target)
    fleet.qvel[1, 0] = np.nan                     # fault injected into the physics state
    with caplog.at_level(logging.WARNING, logger='sim_bridge.simulator'):
        fleet.step(target)
    assert fleet.unstable.tolist() == [False, True, False]
    assert any('unstable' in r.getMessage() and '[1]' in r.getMessage()
               for r in caplog.records)
    assert np.all(np.isfinite(fleet.qpos)) and np.all(np.isfinite(fleet.qvel))
    assert fleet.time[1] == 0.0 and fleet.time[0] > 0
    assert fleet.qpos[1, 2] == fleet.spec.init_height and not fleet.fallen[1]
    fleet.step(target)                            # flag holds for that step only
    assert not fleet.unstable.any()


def test_rotate_inverse_one_robot_is_the_batched_result_bit_for_bit():
    from sim_bridge.simulator import _rotate_inverse
    rng = np.random.default_rng(3)
    q = rng.normal(size=(64, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(64, 3)) * 4.0
    batched = _rotate_inverse(q, v)
    one = np.concatenate([_rotate_inverse(q[i:i + 1], v[i:i + 1]) for i in range(64)])
    np.testing.assert_array_equal(one, batched)     # the float path of N = 1: same bits
    assert one.shape == (64, 3) and one.dtype == np.float64
    for i in range(4):                              # and it is R(q)^T v
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, q[i])
        np.testing.assert_allclose(batched[i], R.reshape(3, 3).T @ v[i], atol=1e-12)


@pytest.mark.parametrize('name', ROBOTS)
def test_base_frame_velocities_and_torque(name):
    fleet = Fleet(name, num_envs=1, seed=0)
    spec, m = fleet.spec, fleet.model
    qpos, qvel = fleet.qpos.copy(), np.zeros_like(fleet.qvel)
    qpos[0, 3:7] = (math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4))  # yaw +90°
    qvel[0, 0:3] = (1.0, 0.0, 0.0)                # world-frame linear velocity, m/s
    qvel[0, 3:6] = (0.1, 0.2, 0.3)                # free joint: base-frame angular velocity
    fleet.set_state(qpos, qvel)
    s = fleet.state()
    np.testing.assert_allclose(s.base_lin_vel[0], [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(s.base_ang_vel[0], [0.1, 0.2, 0.3])
    # torque = position-actuator force at the current state: clip(kp (q* − q) − kv q̇)
    kv = -m.actuator_biasprm[:, 2]
    expected = np.clip(spec.kp * (spec.default_q - s.joint_pos[0]) - kv * s.joint_vel[0],
                       -spec.torque_limit, spec.torque_limit)
    np.testing.assert_allclose(s.joint_torque[0], expected, atol=1e-9)
    # after a step the torque is what the actuators applied at the last substep
    fleet.reset()
    fleet.step(np.tile(spec.q_upper, (1, 1)))
    assert np.all(np.abs(fleet.state().joint_torque) <= spec.torque_limit + 1e-9)
    assert np.abs(fleet.state().joint_torque).max() > 1.0


@pytest.mark.parametrize('name', ROBOTS)
def test_loop_and_rollout_agree_closely(name):
    """The two backends run the same physics (they differ only in the solver warm start)."""
    fa = Fleet(name, num_envs=2, seed=0, backend='loop')
    fb = Fleet(name, num_envs=2, seed=0, backend='rollout')
    for _ in range(50):
        fa.step(_stand(fa))
        fb.step(_stand(fb))
    np.testing.assert_allclose(fa.qpos, fb.qpos, atol=2e-3)
    np.testing.assert_array_equal(fa.state().foot_contact, fb.state().foot_contact)


@pytest.mark.parametrize('name', ROBOTS)
def test_one_robot_steps_as_the_rollout_does(name):
    """A one-robot fleet skips mujoco.rollout (overhead) but must give its physics bit for
    bit: the same robot, seed and targets stepped as robot 0 of a two-robot fleet (which goes
    through mujoco.rollout) ends in the same state, sensors and fall flags."""
    rng = np.random.default_rng(3)
    one = Fleet(name, num_envs=1, seed=0, backend='rollout')
    two = Fleet(name, num_envs=2, seed=0, backend='rollout')
    two.set_state(np.repeat(one.qpos, 2, axis=0), np.repeat(one.qvel, 2, axis=0))
    one.set_state(one.qpos.copy(), one.qvel.copy())
    spec = one.spec
    span = spec.q_upper - spec.q_lower
    for _ in range(60):
        q = spec.default_q + 0.05 * span * rng.standard_normal(spec.n_joints)
        one.step(q[None])
        two.step(np.stack([q, spec.default_q]))
        np.testing.assert_array_equal(one._S[0], two._S[0])
        np.testing.assert_array_equal(one._SD[0], two._SD[0])
        assert one.fallen[0] == two.fallen[0]
        if one.fallen[0]:
            break
    one.close()
    two.close()


@pytest.mark.parametrize('backend', BACKENDS)
def test_base_torque_turns_the_base_and_is_not_kept(backend):
    """base_torque (world axes) acts on the base for that control step only: a torque about
    +y pitches the base about +y; a zero torque and None step the same physics; the step
    after a torque has no torque left in it (the MjData are shared between robots)."""
    name = 'cassie'

    def fleet():
        return Fleet(name, num_envs=2, seed=0, backend=backend)

    kick = np.array([[0.0, 200.0, 0.0], [0.0, 0.0, 0.0]])
    pushed, plain, zero = fleet(), fleet(), fleet()
    for _ in range(5):
        pushed.step(_stand(pushed), base_torque=kick)
        plain.step(_stand(plain))
        zero.step(_stand(zero), base_torque=np.zeros((2, 3)))
    np.testing.assert_array_equal(zero._S, plain._S)
    # pitch rate about world +y, robot 0 (torque) against robot 1 (none)
    assert pushed.qvel[0, 4] > 0.3 and abs(plain.qvel[0, 4]) < 0.05
    np.testing.assert_array_equal(pushed._S[1], plain._S[1])     # no torque on robot 1
    # after the torque: the same step from the same state, with and without history
    fresh = fleet()
    fresh.set_state(pushed.qpos.copy(), pushed.qvel.copy())
    pushed._W[:] = 0.0                                            # same warm start
    pushed.step(_stand(pushed))
    fresh.step(_stand(fresh))
    np.testing.assert_array_equal(pushed.qpos, fresh.qpos)


def test_base_torque_one_robot_is_the_rollout_bit_for_bit():
    one = Fleet('cassie', num_envs=1, seed=0, backend='rollout')
    two = Fleet('cassie', num_envs=2, seed=0, backend='rollout')
    two.set_state(np.repeat(one.qpos, 2, axis=0), np.repeat(one.qvel, 2, axis=0))
    one.set_state(one.qpos.copy(), one.qvel.copy())
    tau = np.array([30.0, -50.0, 5.0])
    for _ in range(10):
        one.step(_stand(one), base_torque=tau[None])
        two.step(_stand(two), base_torque=np.stack([tau, np.zeros(3)]))
        np.testing.assert_array_equal(one._S[0], two._S[0])


def test_bad_base_torque_raises():
    fleet = Fleet('cassie', num_envs=2, seed=0)
    with pytest.raises(ValueError, match='base_torque must have shape'):
        fleet.step(_stand(fleet), base_torque=np.zeros(3))
    with pytest.raises(ValueError, match='NaN or inf'):
        fleet.step(_stand(fleet), base_torque=np.full((2, 3), np.nan))
