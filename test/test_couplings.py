"""Coupled passive joints (sim_bridge.couplings) and the coupled-tarsus Cassie variant.

Checks: the couplings read from cassie_coupled.xml (two linear tarsus-knee equalities) and
none from every other robot; the follower formula; the chain-rule Jacobian against finite
differences of the foot site; the fleet's reset writes the tarsus and the dynamics keep the
equality; the CoM of a ROS state (actuated joints only) equals the CoM of the full qpos;
refusals of unsupported equalities; and the variant agrees with cassie.xml where it must
(mass, standing foot sites) and stands under PD.
"""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sdac_ros.task.com import CenterOfMass
from sdac_ros.task.trajectory import posed_model, standing_feet
from sim_bridge.couplings import JointCouplings
from sim_bridge.robot import known_robots, load_robot
from sim_bridge.simulator import Fleet
from test_cassie_model import FORBIDDEN   # names of the public model ours never reuses

A0, A1 = -1.18740, -0.98975      # tarsus = A0 + A1·knee (cassie_coupled.xml's polycoef)


@pytest.fixture(scope='module')
def spec():
    return load_robot('cassie_coupled')


@pytest.fixture(scope='module')
def model(spec):
    return mujoco.MjModel.from_xml_path(str(spec.model_path))


def test_reads_the_two_tarsus_couplings(spec, model):
    c = JointCouplings(model, spec.joint_names)
    assert len(c) == 2
    assert [spec.joint_names[i] for i in c.leader] == ['left_knee', 'right_knee']
    assert [model.joint(int(np.flatnonzero(model.jnt_qposadr == a)[0])).name
            for a in c.qadr] == ['left_tarsus', 'right_tarsus']
    np.testing.assert_allclose(c.a0, A0)
    np.testing.assert_allclose(c.a1, A1)
    q = np.array(spec.default_q)
    q[3], q[8] = -1.5, -0.9
    np.testing.assert_allclose(c.follower_positions(q), [A0 + A1 * -1.5, A0 + A1 * -0.9])
    # the standing knee puts the tarsus at its welded (zero) angle, as in cassie.xml
    np.testing.assert_allclose(c.follower_positions(np.array(spec.default_q)), 0.0, atol=1e-4)


@pytest.mark.parametrize('robot', [r for r in known_robots() if r != 'cassie_coupled'])
def test_other_robots_have_no_couplings(robot):
    s = load_robot(robot)
    m = mujoco.MjModel.from_xml_path(str(s.model_path))
    c = JointCouplings(m, s.joint_names)
    assert len(c) == 0
    qpos = np.arange(m.nq, dtype=float)
    np.testing.assert_array_equal(c.apply(qpos.copy(), np.zeros(s.n_joints)), qpos)


def test_jacobian_is_the_chain_rule(spec):
    """∂(foot site)/∂q_knee with the tarsus following, against central differences."""
    mj, data, place, jacobian = posed_model(spec)
    sid = mj.site('left_foot_site').id
    q = np.array(spec.default_q)
    q[2] += 0.2
    q[3] -= 0.3
    place(q)
    jacp = np.zeros((3, mj.nv))
    mujoco.mj_jacSite(mj, data, jacp, None, sid)
    J = jacobian(jacp)
    h = 1e-6
    for i in (2, 3, 4):
        qp, qm = q.copy(), q.copy()
        qp[i] += h
        qm[i] -= h
        place(qp)
        p = data.site_xpos[sid].copy()
        place(qm)
        fd = (p - data.site_xpos[sid]) / (2 * h)
        np.testing.assert_allclose(J[:, i], fd, atol=1e-6)
    # the knee column is not the welded one: the tarsus turns back by 0.99 of the knee
    dofs = [mj.jnt_dofadr[mj.joint(n).id] for n in spec.joint_names]
    assert np.linalg.norm(J[:, 3] - jacp[:, dofs[3]]) > 0.1


def test_fleet_reset_and_dynamics_keep_the_linkage(spec):
    fleet = Fleet(spec, num_envs=3, seed=0, reset_noise=0.05)
    m = fleet.model
    c = JointCouplings(m, spec.joint_names)
    jq = [m.jnt_qposadr[m.joint(n).id] for n in spec.joint_names]
    q = fleet.qpos
    np.testing.assert_array_equal(q[:, c.qadr], c.follower_positions(q[:, jq]))
    for _ in range(100):                                   # 2 s under PD at the standing pose
        fleet.step(np.tile(spec.default_q, (3, 1)))
    q = fleet.qpos
    assert not fleet.fallen.any()
    np.testing.assert_allclose(q[:, c.qadr], c.follower_positions(q[:, jq]), atol=5e-3)
    assert np.all(q[:, 2] > 0.95)


def test_com_of_a_state_follows_the_coupling(spec):
    fleet = Fleet(spec, num_envs=2, seed=1, reset_noise=0.2)
    com = CenterOfMass(spec)
    np.testing.assert_allclose(com(fleet.state()), com.from_qpos(fleet.qpos), atol=1e-12)


def test_variant_agrees_with_cassie_where_it_must(spec, model):
    base = load_robot('cassie')
    welded = mujoco.MjModel.from_xml_path(str(base.model_path))
    assert np.isclose(model.body_mass.sum(), welded.body_mass.sum())
    np.testing.assert_allclose(standing_feet(spec), standing_feet(base), atol=1e-5)
    assert list(spec.joint_names) == list(base.joint_names)
    np.testing.assert_array_equal(spec.kp, base.kp)
    text = spec.model_path.read_text()
    assert not [w for w in FORBIDDEN if w in text]


def _model(equality: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(f'''
<mujoco><worldbody><body><freejoint/><geom size="0.1"/>
  <body><joint name="a" axis="0 1 0"/><geom size="0.1"/>
    <body><joint name="p" axis="0 1 0"/><geom size="0.1"/></body></body></body></worldbody>
  <equality>{equality}</equality>
  <actuator><position joint="a"/></actuator></mujoco>''')


@pytest.mark.parametrize('equality, match', [
    ('<joint joint1="p" joint2="a" polycoef="0 1 0.5 0 0"/>', 'linear'),
    ('<joint joint1="a" joint2="p" polycoef="0 1 0 0 0"/>', 'actuated'),
    ('<joint joint1="p" polycoef="0.1 0 0 0 0"/>', 'follow an actuated joint'),
])
def test_unsupported_equalities_are_refused(equality, match):
    with pytest.raises(ValueError, match=match):
        JointCouplings(_model(equality), ['a'])


def test_linear_equality_on_a_small_model():
    m = _model('<joint joint1="p" joint2="a" polycoef="0.1 -2 0 0 0"/>')
    c = JointCouplings(m, ['a'])
    qpos = np.zeros((4, m.nq))
    a = np.array([[0.0], [0.1], [-0.2], [1.0]])
    c.apply(qpos, a)
    np.testing.assert_allclose(qpos[:, m.jnt_qposadr[m.joint('p').id]], 0.1 - 2 * a[:, 0])
