"""Unit tests of sdac_ros.nodes.messages: round trips and validation, without spinning."""
from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Twist
from std_msgs.msg import Float32MultiArray, MultiArrayDimension, UInt8MultiArray

from sdac_ros.nodes import messages as m
from sim_bridge.state import RobotState

JOINTS = tuple(f'{leg}_{j}' for leg in ('FR', 'FL', 'RR', 'RL') for j in ('hip', 'thigh', 'calf'))
FEET = ('FR', 'FL', 'RR', 'RL')
RANGES = {'vx': (-1.0, 2.0), 'vy': (0.0, 0.0), 'wz': (-0.5, 0.5)}


def _state(seed: int = 0, num: int = 2) -> RobotState:
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=(num, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return RobotState(
        base_pos=rng.normal(size=(num, 3)), base_quat=quat,
        base_lin_vel=rng.normal(size=(num, 3)), base_ang_vel=rng.normal(size=(num, 3)),
        joint_pos=rng.normal(size=(num, 12)), joint_vel=rng.normal(size=(num, 12)),
        joint_torque=rng.normal(size=(num, 12)), foot_contact=rng.random((num, 4)) > 0.5)


def test_state_round_trip():
    state = _state()
    force = np.array([10.0, 0.0, 12.5, 3.0])
    msgs = m.state_to_msgs(state, 1, m.time_msg(1_234_567_890), JOINTS, FEET, force)
    assert msgs.odom.header.frame_id == 'odom' and msgs.odom.child_frame_id == 'base_link'
    assert msgs.imu.header.frame_id == 'base_link'
    assert msgs.imu.linear_acceleration_covariance[0] == -1.0
    assert msgs.joint_states.header.stamp.sec == 1 and msgs.imu.header.stamp.nanosec == 234567890
    assert list(msgs.foot_contacts.effort) == force.tolist()
    back = m.msgs_to_state(*msgs, JOINTS, FEET, require_effort=True)
    one = state.take(slice(1, 2))
    for key, value in one.__dict__.items():
        np.testing.assert_allclose(getattr(back, key), value, atol=1e-12, err_msg=key)


def test_state_reorders_names_and_rejects_wrong_ones():
    state = _state()
    msgs = m.state_to_msgs(state, 0, m.time_msg(0), JOINTS, FEET)
    js = msgs.joint_states
    perm = np.random.default_rng(1).permutation(12)
    js.name = [JOINTS[k] for k in perm]
    js.position = [state.joint_pos[0, k] for k in perm]
    js.velocity = [state.joint_vel[0, k] for k in perm]
    js.effort = [state.joint_torque[0, k] for k in perm]
    back = m.msgs_to_state(*msgs, JOINTS, FEET)
    np.testing.assert_allclose(back.joint_pos[0], state.joint_pos[0])
    js.name = list(js.name[:-1]) + ['nope']
    with pytest.raises(ValueError, match='do not match'):
        m.msgs_to_state(*msgs, JOINTS, FEET)
    msgs = m.state_to_msgs(state, 0, m.time_msg(0), JOINTS, FEET)
    msgs.joint_states.velocity = [math.nan] * 12
    with pytest.raises(ValueError, match='NaN'):
        m.msgs_to_state(*msgs, JOINTS, FEET)
    msgs = m.state_to_msgs(state, 0, m.time_msg(0), JOINTS, FEET)
    msgs.joint_states.effort = []
    assert np.all(m.msgs_to_state(*msgs, JOINTS, FEET).joint_torque == 0.0)
    with pytest.raises(ValueError, match='effort'):
        m.msgs_to_state(*msgs, JOINTS, FEET, require_effort=True)


def test_state_to_msgs_rejects_nan():
    state = _state()
    state.joint_pos[0, 3] = math.nan
    with pytest.raises(ValueError, match='joint_pos'):
        m.state_to_msgs(state, 0, m.time_msg(0), JOINTS, FEET)


def test_time_and_clock():
    assert m.time_to_ns(m.time_msg(5_000_000_001)) == 5_000_000_001
    assert m.time_to_sec(m.clock_msg(2_500_000_000).clock) == 2.5
    with pytest.raises(ValueError):
        m.time_msg(-1)


def test_targets_round_trip_and_validation():
    q = np.linspace(-0.5, 0.5, 12)
    msg = m.targets_to_msg(q, JOINTS, m.time_msg(20_000_000))
    np.testing.assert_array_equal(m.targets_from_msg(msg, JOINTS), q)
    msg.name = list(reversed(msg.name))
    msg.position = list(reversed(msg.position))
    np.testing.assert_array_equal(m.targets_from_msg(msg, JOINTS), q)
    bad = m.targets_to_msg(q, JOINTS, m.time_msg(0))
    bad.name = ['x'] + list(bad.name[1:])
    with pytest.raises(ValueError, match='do not match'):
        m.targets_from_msg(bad, JOINTS)
    bad = m.targets_to_msg(q, JOINTS, m.time_msg(0))
    bad.position = [math.inf] + list(bad.position[1:])
    with pytest.raises(ValueError, match='NaN/inf'):
        m.targets_from_msg(bad, JOINTS)
    bad.position = list(bad.position[1:])
    with pytest.raises(ValueError, match='positions'):
        m.targets_from_msg(bad, JOINTS)
    with pytest.raises(ValueError, match='NaN'):
        m.targets_to_msg(np.full(12, math.nan), JOINTS, m.time_msg(0))


def _twist(vx=0.0, vy=0.0, wz=0.0, vz=0.0) -> Twist:
    t = Twist()
    t.linear.x, t.linear.y, t.linear.z, t.angular.z = vx, vy, vz, wz
    return t


def test_twist_validation_clamps_and_drops():
    ok = m.twist_to_command(_twist(1.0, 0.0, 0.2), RANGES)
    np.testing.assert_array_equal(ok.command, [1.0, 0.0, 0.2])
    assert ok.reason == '' and not ok.dropped
    clamped = m.twist_to_command(_twist(5.0, 0.3, -9.0), RANGES)
    np.testing.assert_array_equal(clamped.command, [2.0, 0.0, -0.5])
    assert 'clamped' in clamped.reason and 'vx' in clamped.reason and 'wz' in clamped.reason
    assert m.twist_to_command(_twist(5.0), RANGES, out_of_range='drop').dropped
    for bad in (_twist(math.nan), _twist(wz=math.inf), _twist(vz=-math.inf)):
        check = m.twist_to_command(bad, RANGES)
        assert check.dropped and 'NaN/inf' in check.reason
    back = m.command_to_twist([0.5, 0.0, -0.25])
    np.testing.assert_array_equal(m.twist_to_command(back, RANGES).command, [0.5, 0.0, -0.25])
    with pytest.raises(KeyError):
        m.twist_to_command(_twist(), {'vx': (0, 1)})


def _chunk(steps=5, obs_dim=7, act_dim=3, num_costs=3, seed=0):
    rng = np.random.default_rng(seed)
    return {
        'obs': rng.normal(size=(steps, obs_dim)).astype(np.float32),
        'action': rng.uniform(-1, 1, size=(steps, act_dim)).astype(np.float32),
        'mu_logp': rng.normal(size=steps).astype(np.float32),
        'reward': rng.normal(size=steps).astype(np.float32),
        'costs': rng.random((steps, num_costs)).astype(np.float32),
        'terminated': np.zeros(steps, bool),
        'truncated': np.arange(steps) == steps - 1,
        'next_obs': rng.normal(size=(steps, obs_dim)).astype(np.float32),
    }


def _through_wire(msg: Float32MultiArray) -> Float32MultiArray:
    """What a subscriber receives: serialise and deserialise with the rmw typesupport."""
    from rclpy.serialization import deserialize_message, serialize_message
    return deserialize_message(serialize_message(msg), Float32MultiArray)


def test_transitions_round_trip_and_layout():
    chunk = _chunk()
    msg = m.pack_transitions(7, chunk)
    dims = msg.layout.dim
    assert [d.label for d in dims] == [
        'steps', 'obs:7|action:3|mu_logp:1|reward:1|costs:3|terminated:1|truncated:1|next_obs:7',
        'actor_id:7']
    assert dims[0].size == 5 and dims[1].size == 7 + 3 + 1 + 1 + 3 + 1 + 1 + 7
    assert len(msg.data) == 5 * dims[1].size
    actor, back = m.unpack_transitions(_through_wire(msg), 7, 3, 3)
    assert actor == 7
    assert set(back) == set(m.TRANSITION_FIELDS)
    for key, value in chunk.items():
        assert back[key].shape == value.shape, key
        np.testing.assert_array_equal(back[key], value, err_msg=key)
    assert back['truncated'].dtype == bool and back['truncated'][-1]
    # the row layout, by hand: obs first, then the action, ...
    row0 = np.asarray(msg.data[:dims[1].size])
    np.testing.assert_array_equal(row0[:7], chunk['obs'][0])
    np.testing.assert_array_equal(row0[7:10], chunk['action'][0])
    assert row0[10] == chunk['mu_logp'][0] and row0[11] == chunk['reward'][0]


def test_transitions_wrong_layout_raises():
    msg = m.pack_transitions(0, _chunk())
    with pytest.raises(ValueError, match='do not match'):
        m.unpack_transitions(msg, 8, 3, 3)                    # another obs_dim
    with pytest.raises(ValueError, match='do not match'):
        m.unpack_transitions(msg, 7, 3, 2)                    # another cost count
    short = m.pack_transitions(0, _chunk())
    short.data = short.data[:-1]
    with pytest.raises(ValueError, match='values'):
        m.unpack_transitions(short, 7, 3, 3)
    bare = Float32MultiArray(data=[0.0] * 23)
    with pytest.raises(ValueError, match='3 dims'):
        m.unpack_transitions(bare, 7, 3, 3)
    bad_actor = m.pack_transitions(0, _chunk())
    bad_actor.layout.dim[2] = MultiArrayDimension(label='actor', size=1, stride=1)
    with pytest.raises(ValueError, match='actor_id'):
        m.unpack_transitions(bad_actor, 7, 3, 3)
    nan = m.pack_transitions(0, _chunk())
    nan.data[3] = math.nan
    with pytest.raises(ValueError, match='NaN'):
        m.unpack_transitions(nan, 7, 3, 3)
    flag = m.pack_transitions(0, _chunk())
    flag.data[7 + 3 + 1 + 1 + 3] = 0.5                        # row 0 'terminated'
    with pytest.raises(ValueError, match='terminated'):
        m.unpack_transitions(flag, 7, 3, 3)


def test_pack_transitions_validates():
    chunk = _chunk()
    with pytest.raises(ValueError, match='missing'):
        m.pack_transitions(0, {k: v for k, v in chunk.items() if k != 'costs'})
    with pytest.raises(ValueError, match='steps'):
        m.pack_transitions(0, {**chunk, 'reward': chunk['reward'][:-1]})
    with pytest.raises(ValueError, match='widths'):
        m.pack_transitions(0, {**chunk, 'next_obs': chunk['next_obs'][:, :-1]})
    with pytest.raises(ValueError, match='NaN'):
        m.pack_transitions(0, {**chunk, 'reward': np.full(5, np.nan)})
    with pytest.raises(ValueError, match='actor_id'):
        m.pack_transitions(-1, chunk)


def _safetensors_blob() -> bytes:
    import torch
    from safetensors.torch import save
    return save({'w': torch.arange(6, dtype=torch.float32).reshape(2, 3)})


def test_weights_round_trip_and_validation():
    from rclpy.serialization import deserialize_message, serialize_message
    blob = _safetensors_blob()
    msg = m.pack_weights(blob, version=42)
    wire = deserialize_message(serialize_message(msg), UInt8MultiArray)
    back, version = m.unpack_weights(wire)
    assert back == blob and version == 42
    with pytest.raises(ValueError, match='safetensors'):
        m.pack_weights(b'not a safetensors file')
    bad = m.pack_weights(blob)
    bad.layout.dim = bad.layout.dim[:1]
    with pytest.raises(ValueError, match='layout'):
        m.unpack_weights(bad)
    cut = m.pack_weights(blob)
    cut.data = blob[:-4]
    with pytest.raises(ValueError, match='bytes'):
        m.unpack_weights(cut)


def test_diagnostics_round_trip():
    msg = m.diagnostic_array(m.time_msg(0), 'policy_node: watchdog', 'warn', 'safe stand',
                             {'missing_s': 0.5, 'mode': 'safe_stand'})
    status = m.diagnostic_statuses(msg)
    assert status == {'policy_node: watchdog': ('warn', 'safe stand',
                                                {'missing_s': '0.5', 'mode': 'safe_stand'})}
    with pytest.raises(ValueError, match='level'):
        m.diagnostic_status('x', 'loud', '')


def test_state_to_msgs_reuses_messages():
    """Filling existing messages gives the same messages as building new ones."""
    a, b = _state(seed=3), _state(seed=4)
    stamp = m.time_msg(40_000_000)
    reused = m.state_to_msgs(a, 0, m.time_msg(0), JOINTS, FEET, np.ones(4))
    filled = m.state_to_msgs(b, 1, stamp, JOINTS, FEET, None, out=reused)
    fresh = m.state_to_msgs(b, 1, stamp, JOINTS, FEET, None)
    assert all(x is y for x, y in zip(filled, reused))
    assert tuple(filled) == tuple(fresh)
    q = m.targets_to_msg(np.zeros(12), JOINTS, stamp)
    assert m.targets_to_msg(np.ones(12), JOINTS, stamp, out=q) is q
    assert list(q.position) == [1.0] * 12
