"""Robot specs (config/robots/*.yaml) and their MJCF models; parametrised over every robot."""
from __future__ import annotations

import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from sim_bridge.paths import robots_dir
from sim_bridge.robot import (REQUIRED_FIELDS, RobotConfigError, RobotSpec, UnknownRobotError,
                              known_robots, load_policy_robot, load_robot)

ROBOTS = known_robots()
# identifiers of the public code's models that our own models must never reuse
FORBIDDEN_NAMES = ('torso_to_abduct', 'abduct_fr_to_thigh', 'thigh_fr_to_knee', 'world_to_torso',
                   '_to_thigh_', '_to_knee_', 'toe_fr', 'abduct_fr', 'knee_fr')
PRIMITIVES = {int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE,
                                mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER,
                                mujoco.mjtGeom.mjGEOM_ELLIPSOID)}


def _yaml(name: str) -> dict:
    return yaml.safe_load((robots_dir() / f'{name}.yaml').read_text())


def _write(tmp_path: Path, raw: dict, spec: RobotSpec) -> Path:
    raw = dict(raw)
    raw['model'] = str(spec.model_path)  # absolute, so the temp YAML finds the model
    p = tmp_path / 'robot.yaml'
    p.write_text(yaml.safe_dump(raw))
    return p


def _geom_bottom(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> float:
    """World height of the lowest point of a sphere, capsule or box geom."""
    z, size, R = d.geom_xpos[g][2], m.geom_size[g], d.geom_xmat[g].reshape(3, 3)
    t = m.geom_type[g]
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return z - size[0]
    if t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return z - size[0] - abs(R[2, 2]) * size[1]
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        return z - float(np.abs(R[2]) @ size)
    return z - m.geom_rbound[g]


def test_known_robots_has_the_quadrupeds():
    assert {'mini_cheetah', 'laikago'} <= set(ROBOTS)


@pytest.mark.parametrize('name', ROBOTS)
def test_spec_fields(name):
    spec = load_robot(name)
    n, L = spec.n_joints, spec.n_legs
    assert spec.name == name and spec.model_path.is_file()
    for f in ('q_lower', 'q_upper', 'default_q', 'kp', 'kd', 'torque_limit'):
        a = getattr(spec, f)
        assert a.shape == (n,) and a.dtype == np.float64 and not a.flags.writeable, f
    assert len(spec.foot_geoms) == len(spec.foot_sites) == L == spec.gait_phase_offsets.shape[0]
    assert np.all(spec.q_lower < spec.q_upper)
    assert np.all((spec.q_lower <= spec.default_q) & (spec.default_q <= spec.q_upper))
    assert spec.tilt_threshold == pytest.approx(math.radians(15))
    assert spec.timestep == 0.002 and spec.substeps == 10
    assert set(spec.command_ranges) == {'vx', 'vy', 'wz'}
    assert spec.fall_height < spec.init_height
    # loading by path gives the same spec
    again = load_robot(robots_dir() / f'{name}.yaml')
    assert again.joint_names == spec.joint_names


def test_quadruped_facts():
    for name, b, lo, hi in (('mini_cheetah', 0.3, [-0.75, -1, 0], [0.75, 1.5, 2.8]),
                            ('laikago', 0.35, [-1, -3, -2], [1, 1.5, 2.5])):
        spec = load_robot(name)
        assert spec.leg_names == ('FR', 'FL', 'RR', 'RL')
        np.testing.assert_allclose(spec.gait_phase_offsets, [0, np.pi, np.pi, 0])
        np.testing.assert_allclose(spec.q_lower, np.tile(lo, 4))
        np.testing.assert_allclose(spec.q_upper, np.tile(hi, 4))
        assert spec.com_height_threshold == b
        assert spec.command_ranges == {'vx': (-1.0, 2.0), 'vy': (0.0, 0.0), 'wz': (-0.5, 0.5)}
    mc, lk = load_robot('mini_cheetah'), load_robot('laikago')
    assert np.all(mc.kp == 50) and np.all(mc.kd == 2.5) and np.all(mc.torque_limit == 100)
    assert np.all(lk.kp == 100) and np.all(lk.kd == 5)
    masses = {n: mujoco.MjModel.from_xml_path(str(load_robot(n).model_path)).body_subtreemass[1]
              for n in ('mini_cheetah', 'laikago')}
    assert masses['mini_cheetah'] == pytest.approx(8.97, abs=0.01)
    assert masses['laikago'] == pytest.approx(25.2, abs=0.01)


@pytest.mark.parametrize('name', ROBOTS)
def test_standing_com_clears_b(name):
    """In the default pose with the lowest foot on the ground, the CoM is above b + 2 cm."""
    spec = load_robot(name)
    m = mujoco.MjModel.from_xml_path(str(spec.model_path))
    d = mujoco.MjData(m)
    jq = [m.jnt_qposadr[m.joint(j).id] for j in spec.joint_names]
    d.qpos[:] = m.qpos0
    d.qpos[0:7] = (0, 0, 0, 1, 0, 0, 0)
    d.qpos[jq] = spec.default_q
    mujoco.mj_forward(m, d)
    foot_bottom = min(_geom_bottom(m, d, m.geom(g).id) for g in spec.foot_geoms)
    com_height = d.subtree_com[m.body(spec.base_body).id][2] - foot_bottom
    base_height = -foot_bottom
    assert com_height > spec.com_height_threshold + 0.02, com_height
    assert abs(base_height - spec.init_height) < 0.03  # reset puts the feet near the ground


@pytest.mark.parametrize('name', ROBOTS)
def test_model_is_cheap_and_own(name):
    spec = load_robot(name)
    text = spec.model_path.read_text()
    for bad in FORBIDDEN_NAMES:
        assert bad not in text, f'{spec.model_path.name} reuses the reference name {bad!r}'
    m = mujoco.MjModel.from_xml_path(str(spec.model_path))
    assert m.opt.timestep == spec.timestep
    assert m.nmesh == 0, 'primitive collision geometry only'
    robot = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
    colliding = [g for g in robot if m.geom_contype[g] or m.geom_conaffinity[g]]
    for g in colliding:
        assert int(m.geom_type[g]) in PRIMITIVES, m.geom(g).name
    for i, a in enumerate(colliding):   # no self-collision between robot geoms
        for b in colliding[i + 1:]:
            assert not (m.geom_contype[a] & m.geom_conaffinity[b]
                        or m.geom_contype[b] & m.geom_conaffinity[a]), (m.geom(a).name,
                                                                        m.geom(b).name)
    for g in spec.foot_geoms:           # feet meet the ground
        gid = m.geom(g).id
        ground = [w for w in range(m.ngeom) if m.geom_bodyid[w] == 0]
        assert any(m.geom_contype[gid] & m.geom_conaffinity[w]
                   or m.geom_contype[w] & m.geom_conaffinity[gid] for w in ground)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, 'track') >= 0
    assert m.nlight >= 1


def test_unknown_robot_lists_known_ones():
    with pytest.raises(UnknownRobotError) as e:
        load_robot('no_such_robot')
    msg = str(e.value)
    assert 'no_such_robot' in msg and all(r in msg for r in ROBOTS)
    assert isinstance(e.value, KeyError) and isinstance(e.value, ValueError)


def test_missing_yaml_file():
    with pytest.raises(FileNotFoundError):
        load_robot('/nonexistent/robot.yaml')


@pytest.mark.parametrize('field', REQUIRED_FIELDS)
def test_missing_field_names_field_and_file(tmp_path, field):
    spec = load_robot('mini_cheetah')
    raw = _yaml('mini_cheetah')
    raw.pop(field)
    path = _write(tmp_path, raw, spec)
    if field == 'model':  # _write re-adds the model; write it without
        raw_text = yaml.safe_load(path.read_text())
        raw_text.pop('model')
        path.write_text(yaml.safe_dump(raw_text))
    with pytest.raises(RobotConfigError) as e:
        load_robot(path)
    assert repr(field) in str(e.value) and str(path) in str(e.value)


@pytest.mark.parametrize('field', ['q_lower', 'default_q', 'kp', 'kd', 'torque_limit',
                                   'foot_geoms', 'gait_phase_offsets'])
def test_wrong_length_names_field(tmp_path, field):
    spec = load_robot('mini_cheetah')
    raw = _yaml('mini_cheetah')
    raw[field] = raw[field][:-1]
    with pytest.raises(RobotConfigError, match=re.escape(repr(field))):
        load_robot(_write(tmp_path, raw, spec))


@pytest.mark.parametrize('field, value, needle', [
    ('joint_names', None, 'nope'),
    ('foot_geoms', ['FR_foot', 'FL_foot', 'RR_foot', 'no_geom'], 'no_geom'),
    ('foot_sites', ['FR_foot_site', 'FL_foot_site', 'RR_foot_site', 'no_site'], 'no_site'),
    ('base_body', 'no_body', 'no_body'),
    ('kp', [51] * 12, 'kp'),
    ('kd', [1.0] * 12, 'kd'),
    ('torque_limit', [50] * 12, 'torque_limit'),
    ('timestep', 0.001, 'timestep'),
    ('default_q', [5.0] * 12, 'default_q'),
    ('gait_phase_offsets', [0, 'pi', 'pi', 'import os'], 'gait_phase_offsets'),
    ('command_ranges', {'vx': [1, -1], 'vy': [0, 0], 'wz': [0, 0]}, 'command_ranges'),
    ('substeps', 0, 'substeps'),
])
def test_bad_values_are_named(tmp_path, field, value, needle):
    spec = load_robot('mini_cheetah')
    raw = _yaml('mini_cheetah')
    if field == 'joint_names':
        value = ['nope'] + raw['joint_names'][1:]
    raw[field] = value
    with pytest.raises(RobotConfigError) as e:
        load_robot(_write(tmp_path, raw, spec))
    assert needle in str(e.value) and repr(field) in str(e.value)


def test_unknown_field_rejected(tmp_path):
    spec = load_robot('mini_cheetah')
    raw = _yaml('mini_cheetah')
    raw['kpp'] = 1
    with pytest.raises(RobotConfigError, match='kpp'):
        load_robot(_write(tmp_path, raw, spec))


def test_pi_expressions(tmp_path):
    spec = load_robot('mini_cheetah')
    raw = _yaml('mini_cheetah')
    raw['gait_phase_offsets'] = [0, 'pi/2', '-3*pi/4', 1.5]
    s = load_robot(_write(tmp_path, raw, spec))
    np.testing.assert_allclose(s.gait_phase_offsets, [0, np.pi / 2, -3 * np.pi / 4, 1.5])


def test_actuator_order_must_match_joint_order(tmp_path):
    spec = load_robot('mini_cheetah')
    raw = _yaml('mini_cheetah')
    names = raw['joint_names']
    names[0], names[3] = names[3], names[0]       # FR_hip <-> FL_hip: same limits, wrong order
    with pytest.raises(RobotConfigError, match='actuator 0 must drive joint'):
        load_robot(_write(tmp_path, raw, spec))


def test_variant_inherits_its_base_and_writes_kp_into_the_model(tmp_path):
    from sim_bridge.simulator import build_model
    base = load_robot('laikago')
    var = tmp_path / 'stiff.yaml'
    var.write_text(yaml.safe_dump({'base': str(base.source), 'kp': [150.0] * base.n_joints,
                                   'init_height': float(base.init_height)}))
    spec = load_robot(var)
    assert spec.name == 'stiff' and spec.model_path == base.model_path
    assert spec.bases == ('laikago',) and base.bases == ()
    assert spec.actuator_kp_from_yaml and not base.actuator_kp_from_yaml
    np.testing.assert_array_equal(spec.kp, 150.0)
    np.testing.assert_array_equal(spec.kd, base.kd)
    assert spec.joint_names == base.joint_names
    m, m0 = build_model(spec), build_model(base)
    np.testing.assert_array_equal(m.actuator_gainprm[:, 0], 150.0)
    np.testing.assert_array_equal(m.actuator_biasprm[:, 1], -150.0)
    np.testing.assert_array_equal(m.actuator_biasprm[:, 2], m0.actuator_biasprm[:, 2])
    np.testing.assert_array_equal(m.dof_damping, m0.dof_damping)
    np.testing.assert_array_equal(m.body_mass, m0.body_mass)
    np.testing.assert_array_equal(m0.actuator_gainprm[:, 0], base.kp)   # base untouched
    # a variant of a variant keeps the kp override; a base name works as well as a path
    var2 = tmp_path / 'stiff_low.yaml'
    var2.write_text(yaml.safe_dump({'base': 'stiff.yaml', 'fall_height': 0.1}))
    s2 = load_robot(var2)
    assert s2.actuator_kp_from_yaml and s2.fall_height == 0.1
    assert s2.bases == ('stiff', 'laikago')                 # nearest first
    np.testing.assert_array_equal(build_model(s2).actuator_gainprm[:, 0], 150.0)
    var3 = tmp_path / 'named.yaml'
    var3.write_text(yaml.safe_dump({'base': 'mini_cheetah'}))
    assert load_robot(var3).joint_names == load_robot('mini_cheetah').joint_names


def test_shipped_laikago_kp200_variant():
    spec = load_robot('laikago_kp200')
    base = load_robot('laikago')
    assert spec.model_path == base.model_path and spec.actuator_kp_from_yaml
    np.testing.assert_array_equal(spec.kp, 200.0)
    np.testing.assert_array_equal(base.kp, 100.0)
    for f in ('q_lower', 'q_upper', 'default_q', 'kd', 'torque_limit'):
        np.testing.assert_array_equal(getattr(spec, f), getattr(base, f))


def test_a_policy_finds_its_robot_by_name_or_by_the_yaml_it_was_trained_with(tmp_path):
    """A policy file keeps its robot's name and the YAML trained with (`robot_file`): a
    variant outside config/robots is found through the file, a lost file is named."""
    assert load_policy_robot({'robot': 'laikago'}).name == 'laikago'
    var = tmp_path / 'laikago_soft.yaml'
    var.write_text(yaml.safe_dump({'base': 'laikago', 'kp': [80.0] * 12}))
    assert load_policy_robot({'robot': str(var)}).name == 'laikago_soft'   # a checkpoint's
    spec = load_policy_robot({'robot': 'laikago_soft', 'robot_file': str(var)})
    assert spec.name == 'laikago_soft' and spec.bases == ('laikago',)
    np.testing.assert_array_equal(spec.kp, 80.0)
    var.unlink()
    with pytest.raises(UnknownRobotError, match="'laikago_soft'.*laikago_soft.yaml, is gone"):
        load_policy_robot({'robot': 'laikago_soft', 'robot_file': str(var)})
    with pytest.raises(UnknownRobotError, match="'laikago_soft', which is not in"):
        load_policy_robot({'robot': 'laikago_soft'})


def test_variant_errors_are_named(tmp_path):
    base = load_robot('laikago')
    bad = tmp_path / 'bad.yaml'
    # model-held fields other than kp must still agree with the MJCF
    bad.write_text(yaml.safe_dump({'base': str(base.source), 'kd': [1.0] * base.n_joints}))
    with pytest.raises(RobotConfigError, match="field 'kd'"):
        load_robot(bad)
    bad.write_text(yaml.safe_dump({'base': 'bad.yaml'}))
    with pytest.raises(RobotConfigError, match='own base'):
        load_robot(bad)
    a, b = tmp_path / 'a.yaml', tmp_path / 'b.yaml'
    a.write_text(yaml.safe_dump({'base': 'b.yaml'}))
    b.write_text(yaml.safe_dump({'base': 'a.yaml'}))
    with pytest.raises(RobotConfigError, match='cycle'):
        load_robot(a)
    bad.write_text(yaml.safe_dump({'base': 'no_such_robot'}))
    with pytest.raises(UnknownRobotError, match='known robots'):
        load_robot(bad)
    bad.write_text(yaml.safe_dump({'base': 3}))
    with pytest.raises(RobotConfigError, match="field 'base'"):
        load_robot(bad)
    bad.write_text(yaml.safe_dump({'base': str(base.source), 'kp': [1.0] * 3}))
    with pytest.raises(RobotConfigError, match="'kp'"):
        load_robot(bad)


def test_a_reset_pose_that_cannot_stand_is_rejected(tmp_path):
    """A variant that moves init_height or default_q alone resets its robots into the
    ground, into the air or toppling: load_robot names the field (sim_bridge.robot.
    _check_stance); a crouch that moves both, with the CoM over the soles, loads."""
    base = load_robot('cassie')
    var = tmp_path / 'cassie_pose.yaml'

    def variant(**fields):
        var.write_text(yaml.safe_dump({'base': 'cassie', **fields}))
        return var
    with pytest.raises(RobotConfigError, match=r"'init_height'.*0\.0\d+ m above the ground"):
        load_robot(variant(init_height=float(base.init_height) + 0.05))
    with pytest.raises(RobotConfigError, match=r"'init_height'.*m below the ground"):
        load_robot(variant(init_height=float(base.init_height) - 0.02))
    # hip pitch +0.25 rad on both legs swings the soles forwards, out from under the CoM
    q = base.default_q.copy()
    q[[2, 7]] += 0.25
    with pytest.raises(RobotConfigError, match=r"'default_q'.*outside the support polygon"):
        load_robot(variant(default_q=q.tolist(), init_height=float(base.init_height) - 0.017))
    # session 34's crouch (pelvis 0.98 m, soles flat, CoM over their centre) stands
    crouch = [0.0, 0.0, 0.8362, -1.5903, -1.5397] * 2
    assert load_robot(variant(default_q=crouch, init_height=0.983)).name == 'cassie_pose'
    # the quadrupeds' stands as shipped (sphere feet) pass the same check
    for name in ('mini_cheetah', 'laikago'):
        load_robot(name)
