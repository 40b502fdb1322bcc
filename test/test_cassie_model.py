"""The Cassie model (sim_bridge/models/cassie.xml + config/robots/cassie.yaml).

Checks: the MJCF compiles into an open kinematic tree (no equality constraints, tendons or
passive joints) with primitive collision shapes where only the soles and the pelvis guard
meet the ground; the masses; Pinocchio builds the same tree from the same file (same total
mass, same centre of mass as MuJoCo over random configurations); the joint conventions
(mirrored right leg, flat soles in the standing pose); it stands 10 s under PD at its default
pose in the fleet; and it steps fast (primitive shapes).
"""
from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim_bridge.robot import load_robot
from sim_bridge.simulator import Fleet

MASS = 33.312           # kg: every body of the published model is kept
COM_TOL = 1e-3          # m: Pinocchio vs MuJoCo centre of mass
COLLIDING = {'ground', 'left_foot', 'right_foot', 'pelvis_guard'}
PRIMITIVES = {int(t) for t in (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_SPHERE,
                                mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_BOX)}
# phrases and names of the public model that ours must never reuse
FORBIDDEN = ('Dynamic Robotics', 'cassie_pelvis', 'achilles', 'plantar', 'heel_spring',
             'knee_spring', 'foot_crank', 'mesh')


@pytest.fixture(scope='module')
def spec():
    return load_robot('cassie')


@pytest.fixture(scope='module')
def model(spec):
    return mujoco.MjModel.from_xml_path(str(spec.model_path))


def _joint_qpos_adr(m: mujoco.MjModel, names) -> np.ndarray:
    """(n,) qpos addresses of the named hinge joints."""
    return np.array([m.jnt_qposadr[m.joint(j).id] for j in names])


def _standing_data(m: mujoco.MjModel, spec, q=None) -> mujoco.MjData:
    """MjData with the base upright at init_height and the joints at q (default_q)."""
    d = mujoco.MjData(m)
    d.qpos[2] = spec.init_height
    d.qpos[3] = 1.0
    d.qpos[_joint_qpos_adr(m, spec.joint_names)] = spec.default_q if q is None else q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    return d


def _random_qpos(m: mujoco.MjModel, spec, rng: np.random.Generator) -> np.ndarray:
    """A random MuJoCo qpos (nq,): base anywhere, any orientation, joints inside their range."""
    q = np.zeros(m.nq)
    q[0:3] = rng.uniform(-1.0, 1.0, 3) + (0.0, 0.0, 1.0)     # base position, m
    quat = rng.standard_normal(4)
    q[3:7] = quat / np.linalg.norm(quat)                     # (w, x, y, z), unit
    q[_joint_qpos_adr(m, spec.joint_names)] = rng.uniform(spec.q_lower, spec.q_upper)
    return q


def _to_pinocchio(pm: pin.Model, m: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """MuJoCo qpos → Pinocchio q: free flyer (x y z qx qy qz qw), hinges by joint name."""
    q = np.zeros(pm.nq)
    for jid in range(1, pm.njoints):
        jm, name = pm.joints[jid], pm.names[jid]
        if jm.nq == 7:                                       # the floating base
            a = m.jnt_qposadr[0]
            q[jm.idx_q:jm.idx_q + 7] = qpos[[a, a + 1, a + 2, a + 4, a + 5, a + 6, a + 3]]
        else:
            assert jm.nq == 1, f'unexpected Pinocchio joint {name} ({jm.shortname()})'
            q[jm.idx_q] = qpos[m.jnt_qposadr[m.joint(name).id]]
    return q


def _pinocchio_models(path: str) -> dict[str, pin.Model]:
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', DeprecationWarning)
        return {
            # the file's own free joint becomes the free-flyer root
            'file free joint': pin.buildModelFromMJCF(path),
            # the form the task's CenterOfMass uses
            'free-flyer root': pin.buildModelFromMJCFAndRootJoint(path, pin.JointModelFreeFlyer()),
        }


def test_compiles_as_an_open_tree(spec, model):
    m = model
    assert m.nq == 7 + 10 and m.nv == 6 + 10 and m.nu == 10
    assert m.neq == 0 and m.ntendon == 0 and m.nmesh == 0
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    # every other joint is an actuated hinge: no passive joints the task would not see
    hinges = {m.joint(j).name for j in range(1, m.njnt)}
    assert hinges == set(spec.joint_names)
    assert all(m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in range(1, m.njnt))
    # actuator order = YAML joint order = action order
    assert [m.joint(m.actuator_trnid[i, 0]).name for i in range(m.nu)] == list(spec.joint_names)
    assert m.opt.timestep == pytest.approx(0.002)
    assert m.camera('track').id >= 0 and m.nlight >= 1
    for s in spec.foot_sites:
        assert m.site(s).id >= 0


def test_primitive_geometry_and_ground_only_contacts(spec, model):
    m = model
    assert {int(t) for t in m.geom_type} <= PRIMITIVES
    colliding = {m.geom(g).name for g in range(m.ngeom)
                 if m.geom_contype[g] or m.geom_conaffinity[g]}
    assert colliding == COLLIDING
    assert set(spec.foot_geoms) <= colliding
    ground = m.geom('ground').id
    for g in range(m.ngeom):
        for h in range(m.ngeom):
            if g != h and m.geom(g).name in COLLIDING and m.geom(h).name in COLLIDING:
                meet = bool(m.geom_contype[g] & m.geom_conaffinity[h]
                            or m.geom_contype[h] & m.geom_conaffinity[g])
                assert meet == (ground in (g, h)), (m.geom(g).name, m.geom(h).name)


def test_no_text_of_the_public_model(spec):
    text = spec.model_path.read_text()
    for phrase in FORBIDDEN:
        assert phrase.lower() not in text.lower(), phrase


def test_masses(model):
    m = model
    assert float(m.body_mass.sum()) == pytest.approx(MASS, abs=1e-3)
    assert m.body('pelvis').mass[0] == pytest.approx(10.33)
    left = sum(m.body_mass[b] for b in range(m.nbody) if m.body(b).name.startswith('left_'))
    right = sum(m.body_mass[b] for b in range(m.nbody) if m.body(b).name.startswith('right_'))
    assert left == pytest.approx(right) and left == pytest.approx((MASS - 10.33) / 2)


def test_pinocchio_matches_mujoco_mass_and_com(spec, model):
    m = model
    d = mujoco.MjData(m)
    root = m.body(spec.base_body).id
    rng = np.random.default_rng(0)
    qposes = [_random_qpos(m, spec, rng) for _ in range(20)]
    for label, pm in _pinocchio_models(str(spec.model_path)).items():
        pd = pm.createData()
        assert pm.nq == m.nq and pm.nv == m.nv, label
        assert {pm.names[j] for j in range(2, pm.njoints)} == set(spec.joint_names), label
        assert sum(I.mass for I in pm.inertias) == pytest.approx(MASS, abs=1e-3), label
        worst = 0.0
        for qpos in qposes:
            d.qpos[:] = qpos
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            com_pin = pin.centerOfMass(pm, pd, _to_pinocchio(pm, m, qpos), False)
            worst = max(worst, float(np.abs(com_pin - d.subtree_com[root]).max()))
        assert worst < COM_TOL, f'{label}: CoM differs by {worst:.2e} m'


def test_pinocchio_matches_mujoco_kinematics(spec, model):
    """The same joint axes and link offsets: foot bodies coincide over random poses."""
    m = model
    d = mujoco.MjData(m)
    pm = _pinocchio_models(str(spec.model_path))['file free joint']
    pd = pm.createData()
    rng = np.random.default_rng(1)
    for _ in range(20):
        qpos = _random_qpos(m, spec, rng)
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        pin.framesForwardKinematics(pm, pd, _to_pinocchio(pm, m, qpos))
        for leg in spec.leg_names:
            body = f'{leg}_foot_link'
            frame = pd.oMf[pm.getFrameId(body)]
            np.testing.assert_allclose(frame.translation, d.xpos[m.body(body).id], atol=1e-9)
            np.testing.assert_allclose(frame.rotation, d.xmat[m.body(body).id].reshape(3, 3),
                                       atol=1e-9)


def test_conventions_mirrored_legs_and_flat_soles(spec, model):
    m = model
    d = _standing_data(m, spec)
    lf, rf = (d.geom_xpos[m.geom(g).id] for g in spec.foot_geoms)
    np.testing.assert_allclose(lf * (1, -1, 1), rf, atol=1e-9)     # mirror images in y
    for g in spec.foot_geoms:                                      # soles flat when standing
        assert d.geom_xmat[m.geom(g).id][8] > np.cos(np.radians(0.5))
    for s in spec.foot_sites:                                      # sites on the sole bottom
        assert abs(d.site_xpos[m.site(s).id][2] - (spec.init_height - 1.0077)) < 1e-3
    assert d.subtree_com[m.body(spec.base_body).id][2] - spec.init_height + 1.0077 \
        > spec.com_height_threshold + 0.15                         # CoM 0.88 m on the ground
    # one range table for both legs: a positive hip roll spreads each leg outwards,
    # a positive hip yaw turns each foot's toe outwards
    for i_joint, check in ((0, 'roll'), (1, 'yaw')):
        q = spec.default_q.copy()
        q[[i_joint, i_joint + 5]] += 0.2
        d2 = _standing_data(m, spec, q)
        for sign, g in zip((1, -1), spec.foot_geoms):
            gid = m.geom(g).id
            if check == 'roll':
                assert sign * (d2.geom_xpos[gid][1] - d.geom_xpos[gid][1]) > 0.05
            else:
                assert sign * d2.geom_xmat[gid].reshape(3, 3)[1, 0] > 0.15


def test_stands_10_s_at_the_default_pose(spec):
    """PD at default_q from the fleet's noisy reset: upright, CoM high, feet down, 10 s."""
    n = 4
    fleet = Fleet(spec, num_envs=n, seed=0)
    d = mujoco.MjData(fleet.model)
    root = fleet.model.body(spec.base_body).id
    target = np.tile(spec.default_q, (n, 1))
    max_tilt, min_com = 0.0, np.inf
    for _ in range(500):                                # 500 control steps = 10 s
        fleet.step(target)
        quat = fleet.qpos[:, 3:7]
        up_z = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)
        max_tilt = max(max_tilt, float(np.arccos(np.clip(up_z, -1.0, 1.0)).max()))
        for i in range(n):
            d.qpos[:] = fleet.qpos[i]
            mujoco.mj_kinematics(fleet.model, d)
            mujoco.mj_comPos(fleet.model, d)
            min_com = min(min_com, float(d.subtree_com[root][2]))
    s = fleet.state()
    assert not fleet.fallen.any() and not fleet.unstable.any()
    assert max_tilt < spec.tilt_threshold
    assert min_com > spec.com_height_threshold + 0.1
    assert np.all(s.foot_contact)
    assert np.abs(s.base_lin_vel).max() < 0.01 and np.abs(s.joint_vel).max() < 0.05


def test_steps_cheaply(spec, model):
    """Cheap to step (the public model's meshes ran about 6k steps/s): primitive geoms only
    and few contacts while standing. The step rate itself is a benchmark
    (`bench/bench_physics.py --robots cassie`), not a timed test."""
    m = model
    assert m.nmesh == 0
    d = _standing_data(m, spec)
    d.ctrl[:] = spec.default_q
    for _ in range(200):
        mujoco.mj_step(m, d)
    assert 0 < d.ncon <= 4 * spec.n_legs           # feet on the ground, nothing else touching
    assert m.nv <= 6 + spec.n_joints + 6           # no hidden passive linkage dofs
