"""Pinocchio centre of mass against MuJoCo's subtree_com, for every known robot."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sdac_ros.task import CenterOfMass
from sim_bridge.couplings import JointCouplings
from sim_bridge.robot import known_robots, load_robot
from sim_bridge.state import RobotState


def random_qpos(mj: mujoco.MjModel, rng: np.random.Generator, num: int) -> np.ndarray:
    """(num, nq) random configurations: any base pose, every joint uniform in its range."""
    qpos = np.repeat(mj.qpos0[None], num, 0)
    for j in range(mj.njnt):
        a, kind = mj.jnt_qposadr[j], mj.jnt_type[j]
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            qpos[:, a:a + 3] = rng.uniform(-2.0, 2.0, (num, 3))
            quat = rng.normal(size=(num, 4))
            qpos[:, a + 3:a + 7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        elif kind == mujoco.mjtJoint.mjJNT_BALL:
            quat = rng.normal(size=(num, 4))
            qpos[:, a:a + 4] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        else:
            lo, hi = mj.jnt_range[j] if mj.jnt_limited[j] else (-np.pi, np.pi)
            qpos[:, a] = rng.uniform(lo, hi, num)
    return qpos


@pytest.mark.parametrize('robot', known_robots())
def test_pinocchio_com_matches_mujoco(robot):
    spec = load_robot(robot)
    com = CenterOfMass(spec)
    mj = mujoco.MjModel.from_xml_path(str(spec.model_path))
    data = mujoco.MjData(mj)
    root = mj.body(spec.base_body).id
    # the base is the robot's root body: its subtree holds the whole robot's mass
    assert com.mass == pytest.approx(mj.body_subtreemass[root], rel=1e-9)
    qpos = random_qpos(mj, np.random.default_rng(0), 50)
    expected = np.empty((len(qpos), 3))
    for i, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(mj, data)
        mujoco.mj_comPos(mj, data)
        expected[i] = data.subtree_com[root]
    got = com.from_qpos(qpos)
    assert got.shape == (50, 3)
    err = np.linalg.norm(got - expected, axis=1)
    assert err.max() < 1e-3, f'{robot}: CoM differs by up to {err.max() * 1e3:.3f} mm'

    # the RobotState path (base pose + actuated joints) gives the same CoM when the other
    # joints sit at qpos0, except passive joints coupled to actuated ones, which follow them
    jadr = [mj.jnt_qposadr[mj.joint(n).id] for n in spec.joint_names]
    qpos_ref = np.repeat(mj.qpos0[None], len(qpos), 0)
    qpos_ref[:, :7] = qpos[:, :7]
    qpos_ref[:, jadr] = qpos[:, jadr]
    JointCouplings(mj, spec.joint_names).apply(qpos_ref, qpos[:, jadr])
    n = len(qpos)
    state = RobotState(base_pos=qpos[:, :3], base_quat=qpos[:, 3:7],
                       base_lin_vel=np.zeros((n, 3)), base_ang_vel=np.zeros((n, 3)),
                       joint_pos=qpos[:, jadr], joint_vel=np.zeros((n, spec.n_joints)),
                       joint_torque=np.zeros((n, spec.n_joints)),
                       foot_contact=np.zeros((n, spec.n_legs), bool))
    np.testing.assert_allclose(com(state), com.from_qpos(qpos_ref), atol=1e-12)


def test_com_bad_shape():
    com = CenterOfMass(load_robot(known_robots()[0]))
    with pytest.raises(ValueError, match='qpos'):
        com.from_qpos(np.zeros((2, com.nq_mujoco + 1)))
