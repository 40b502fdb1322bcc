"""The reference's swing-leg placement term (TaskConfig.placement_gains): its robot data, its
signals against MuJoCo's own kinematics, how it joins the action, and what it buys: Cassie
stepping 2 cm high open loop survives exploration noise."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import yaml

from sdac_ros.task import LocomotionController, TaskConfig
from sdac_ros.task.placement import FootPlacement, placement_axis_signs
from sim_bridge.paths import robots_dir
from sim_bridge.robot import RobotConfigError, load_robot
from sim_bridge.simulator import Fleet
from test_attitude import _falls   # open-loop falls of a reference under action noise

GAINS = (-1.0, 0.3, 1.0)
ANKLE = (-0.3, 0.2)   # config/train_cassie.yaml's ankle term


def _variant(tmp_path, **fields) -> str:
    path = tmp_path / 'variant.yaml'
    path.write_text(yaml.safe_dump({'base': str(robots_dir() / 'cassie.yaml'), **fields}))
    return str(path)


def test_placement_joints_are_read_and_checked(tmp_path):
    spec = load_robot('cassie')
    names = spec.joint_names
    assert [names[j] for j in spec.placement_joints[0]] == ['left_hip_pitch', 'right_hip_pitch']
    assert [names[j] for j in spec.placement_joints[1]] == ['left_hip_roll', 'right_hip_roll']
    assert load_robot('mini_cheetah').placement_joints is None
    good = {'pitch': ['left_hip_pitch', 'right_hip_pitch'],
            'roll': ['left_hip_roll', 'right_hip_roll']}
    for bad in (['left_hip_pitch', 'right_hip_pitch'],                      # not a mapping
                {'pitch': good['pitch']},                                   # roll missing
                {**good, 'roll': ['left_hip_roll']},                        # count
                {**good, 'roll': ['left_hip_roll', 'nose']},                # unknown joint
                {**good, 'roll': ['left_hip_pitch', 'right_hip_roll']},     # in both lists
                {**good, 'pitch': ['right_hip_pitch', 'left_hip_pitch']}):  # other leg's foot
        with pytest.raises(RobotConfigError, match='placement_joints'):
            load_robot(_variant(tmp_path, placement_joints=bad))


def test_gains_are_validated_and_need_the_robot_data():
    with pytest.raises(ValueError, match='placement_gains'):
        TaskConfig(placement_gains=(1.0, 0.0))
    with pytest.raises(ValueError, match='placement_gains'):
        TaskConfig(placement_gains=(1.0, float('nan'), 0.0))
    with pytest.raises(ValueError, match='placement_joints'):
        LocomotionController(load_robot('mini_cheetah'), 1, TaskConfig(placement_gains=GAINS))
    assert LocomotionController(load_robot('cassie'), 1, TaskConfig()).placement is None


def test_axis_signs_follow_the_model():
    """Cassie's YAML: positive hip pitch swings a leg forwards; positive hip roll spreads it
    outwards, i.e. the left foot to +y and the right foot to −y."""
    sx, sy = placement_axis_signs(load_robot('cassie'))
    np.testing.assert_array_equal(sx, [1.0, 1.0])
    np.testing.assert_array_equal(sy, [1.0, -1.0])


def _random_fleet(n: int = 6, seed: int = 0) -> Fleet:
    """n Cassies at random poses, headings, tilts and velocities (no stepping)."""
    fleet = Fleet('cassie', num_envs=n, seed=seed)
    spec, rng = fleet.spec, np.random.default_rng(seed)
    qpos, qvel = fleet.qpos.copy(), rng.normal(0.0, 0.5, fleet.qvel.shape)
    for i in range(n):
        yaw, pitch, roll = rng.uniform(-math.pi, math.pi), *rng.uniform(-0.3, 0.3, 2)
        quat = np.empty(4)
        mujoco.mju_euler2Quat(quat, np.array([roll, pitch, yaw]), 'xyz')   # R_z R_y R_x
        qpos[i, 0:3] = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), 0.9
        qpos[i, 3:7] = quat
        q = spec.default_q + rng.uniform(-0.2, 0.2, spec.n_joints)
        qpos[i, fleet._jq] = np.clip(q, spec.q_lower, spec.q_upper)
    fleet.set_state(qpos, qvel)
    return fleet


def test_com_and_feet_agree_with_mujoco():
    fleet = _random_fleet()
    place = FootPlacement(fleet.spec, GAINS)
    com, feet = place.positions(fleet.state())
    m, d = fleet.model, mujoco.MjData(fleet.model)
    sites = [m.site(s).id for s in fleet.spec.foot_sites]
    for i in range(fleet.num_envs):
        d.qpos[:] = fleet.qpos[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        np.testing.assert_allclose(com[i], d.subtree_com[0], atol=1e-9)
        np.testing.assert_allclose(feet[i], d.site_xpos[sites], atol=1e-9)
    fleet.close()


def test_offsets_are_the_stated_formula():
    """Each swing leg's pitch joint gets s^x·c_d·d_x and its roll joint s^y·(k_vy·v_y + k_φ·φ),
    with d_x, v_y and φ computed here from MuJoCo's kinematics and the world-frame qvel; the
    stance legs and every other joint get nothing."""
    fleet = _random_fleet(seed=1)
    spec = fleet.spec
    place = FootPlacement(spec, GAINS)
    stance = np.array([[True, False], [False, True], [True, False],
                       [False, True], [True, True], [False, False]])
    roll = np.random.default_rng(2).uniform(-0.2, 0.2, fleet.num_envs)
    out = place.offsets(fleet.state(), stance, roll)
    m, d = fleet.model, mujoco.MjData(fleet.model)
    sites = [m.site(s).id for s in spec.foot_sites]
    (pl, pr), (rl, rr) = spec.placement_joints
    c_d, k_vy, k_phi = GAINS
    for i in range(fleet.num_envs):
        d.qpos[:] = fleet.qpos[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        w, x, y, z = fleet.qpos[i, 3:7]
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        h, left = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw),
                                                                      math.cos(yaw)])
        legs = np.flatnonzero(stance[i]) if stance[i].any() else np.arange(2)
        foot = d.site_xpos[sites][legs, :2].mean(0)
        d_x = (d.subtree_com[0][:2] - foot) @ h
        v_y = fleet.qvel[i, 0:2] @ left                     # free joint: world-frame velocity
        expect = np.zeros(spec.n_joints)
        for leg, (pj, rj, sy) in enumerate(((pl, rl, 1.0), (pr, rr, -1.0))):
            if not stance[i, leg]:
                expect[pj] = c_d * d_x
                expect[rj] = sy * (k_vy * v_y + k_phi * roll[i])
        np.testing.assert_allclose(out[i], expect, atol=1e-9)
    fleet.close()


def test_the_term_joins_the_action_before_the_filter():
    """With only the placement term on, the filtered action moves by β·Δq/(upper − lower):
    q* − q_ref = β·Δq for a zero policy action from a zero filter state."""
    spec = load_robot('cassie')
    ctrl = LocomotionController(spec, 2, TaskConfig(placement_gains=GAINS))
    fleet = _random_fleet(n=2, seed=3)
    state = fleet.state()
    t = np.array([0.05, 0.2])                               # a swing leg in each robot
    ctrl.observation(state, np.zeros((2, 3)), t)
    stance = np.sin(ctrl.phases(t)) <= 0.0
    w, x, y, z = state.base_quat.T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    dq = FootPlacement(spec, GAINS).offsets(state, stance, roll)
    assert np.abs(dq).max() > 1e-3
    target = ctrl.action_to_target(np.zeros((2, spec.n_joints)), t)
    beta = ctrl.config.action_filter
    np.testing.assert_allclose(target - spec.default_q, beta * dq, atol=1e-12)
    fleet.close()


def test_placement_lets_cassie_step_higher_under_exploration_noise():
    """Cassie stepping in place open loop (the recipe's ankle term, zero command) on a 2 cm
    lift (the recipe's is 1 cm) under σ = 0.018: many robots fall sideways or backwards
    without the term, few with it."""
    without = _falls('cassie', 0.018, 0.02, steps=400, ankle_gains=ANKLE)
    with_ = _falls('cassie', 0.018, 0.02, steps=400, ankle_gains=ANKLE, placement_gains=GAINS)
    assert without >= 0.25 and with_ <= 0.1, (without, with_)
