"""Safety of the graph under bad input (process level: sim_bridge_node + policy_node).

- /cmd_vel with NaN, inf or values past the limits: clamped or dropped, /joint_commands stay
  finite and inside the joint range;
- /joint_commands with wrong names or NaN: dropped by sim_bridge_node, never stepped;
- /joint_states missing longer than the watchdog timeout: damped safe stand (targets → default
  pose) reported on /diagnostics until the state returns;
- weights that do not match the network: refused, the running policy kept.
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_graph import RosGraph, stamps_ns  # noqa: E402


@pytest.fixture(scope='module')
def spec():
    from sim_bridge.robot import load_robot
    return load_robot('mini_cheetah')


@pytest.fixture(scope='module')
def graph():
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    g = RosGraph()
    try:
        g.start_probe()
        g.record('joint_commands', JointState)
        g.record('joint_states', JointState)
        g.record('/solo/joint_states', JointState)
        g.record('/diagnostics', DiagnosticArray)
        g.spawn('sim_bridge.node', 'sim_bridge_node', mode='lockstep', diagnostics_period=0.2)
        g.spawn('sdac_ros.nodes.policy_node', 'policy_node', random_init=True,
                use_sim_time=True, watchdog_timeout=0.3, safe_stand_ramp=0.3,
                diagnostics_period=0.2)
        # a second simulator without a policy, to watch single commands
        g.spawn('sim_bridge.node', 'solo_sim', mode='lockstep', diagnostics_period=0.2,
                ns='/solo')
        g.spin_until(lambda: len(g.received['joint_commands']) > 10, 90.0, '/joint_commands')
        g.spin_until(lambda: len(g.received['/solo/joint_states']) > 0, 30.0, 'solo state')
        yield g
    finally:
        g.close()


def _latest(g: RosGraph, suffix: str, after: float = 0.0):
    found = [s for t, s in g.diagnostics(suffix) if t >= after]
    return found[-1] if found else None


def _wait_status(g: RosGraph, suffix: str, predicate, timeout: float, what: str):
    import time
    start = time.monotonic()
    g.spin_until(lambda: (s := _latest(g, suffix, start)) is not None and predicate(s),
                 timeout, what)
    return _latest(g, suffix, start)


def _assert_commands_safe(g: RosGraph, spec, since: int) -> None:
    q = np.array([m.position for _, m in g.received['joint_commands'][since:]])
    assert len(q) > 0
    assert np.all(np.isfinite(q))
    assert np.all(q >= spec.q_lower - 1e-9) and np.all(q <= spec.q_upper + 1e-9)


def test_bad_cmd_vel_is_clamped_or_dropped(graph, spec):
    from geometry_msgs.msg import Twist

    g = graph
    pub = g.node.create_publisher(Twist, 'cmd_vel', 10)
    since = len(g.received['joint_commands'])
    far = Twist()
    far.linear.x, far.linear.y, far.angular.z = 100.0, 5.0, -9.0
    pub.publish(far)
    status = _wait_status(g, ': policy', lambda s: int(s[2]['cmd_vel_clamped']) >= 1, 20.0,
                          'a clamped /cmd_vel')
    hi, lo = spec.command_ranges['vx'][1], spec.command_ranges['wz'][0]
    assert [float(v) for v in status[2]['command'].split()] == [hi, 0.0, lo]
    for bad in (math.nan, math.inf, -math.inf):
        msg = Twist()
        msg.linear.x = bad
        pub.publish(msg)
        g.spin(0.1)
    msg = Twist()
    msg.angular.z = math.nan
    pub.publish(msg)
    status = _wait_status(g, ': policy', lambda s: int(s[2]['cmd_vel_dropped']) >= 4, 20.0,
                          'four dropped /cmd_vel')
    # the command in use is still the clamped one: NaN/inf never replaced it
    assert [float(v) for v in status[2]['command'].split()] == [hi, 0.0, lo]
    g.spin(0.5)
    _assert_commands_safe(g, spec, since)
    log = g.output('policy_node')
    assert 'clamped /cmd_vel' in log and 'dropped /cmd_vel' in log
    stop = Twist()
    pub.publish(stop)
    _wait_status(g, ': policy', lambda s: s[2]['command'] == '0 0 0', 20.0, 'zero command')


def test_bad_joint_commands_never_reach_the_joints(graph, spec):
    from sensor_msgs.msg import JointState

    g = graph
    solo = g.received['/solo/joint_states']
    pub = g.node.create_publisher(JointState, '/solo/joint_commands', 10)
    g.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, 'solo_sim subscription')
    before = len(solo)
    stamp0 = stamps_ns(solo)[-1]
    nan = JointState(name=list(spec.joint_names), position=[math.nan] * spec.n_joints)
    wrong = JointState(name=['x'] + list(spec.joint_names[1:]),
                       position=list(spec.default_q))
    short = JointState(name=list(spec.joint_names[:-1]), position=list(spec.default_q[:-1]))
    for msg in (nan, wrong, short):
        pub.publish(msg)
    status = _wait_status(g, 'solo_sim: robot', lambda s: int(s[2]['dropped_commands']) >= 3,
                          20.0, 'three dropped joint commands')
    # no physics step happened: every state since carries the old stamp (heartbeats only)
    assert all(s == stamp0 for s in stamps_ns(solo[before:]))
    assert float(status[2]['sim_time']) == stamp0 * 1e-9
    assert 'dropped /joint_commands' in g.output('solo_sim')
    # a good command (unstamped) steps exactly once
    pub.publish(JointState(name=list(spec.joint_names), position=list(spec.default_q)))
    g.spin_until(lambda: stamps_ns(solo)[-1] > stamp0, 20.0, 'one step after a good command')
    assert stamps_ns(solo)[-1] - stamp0 == 20_000_000
    q = np.array([m.position for _, m in solo])
    assert np.all(np.isfinite(q))
    # the main loop never stopped
    _assert_commands_safe(graph, spec, 0)


def test_mismatched_weights_are_refused_and_the_policy_kept(graph, spec):
    from std_msgs.msg import MultiArrayDimension, UInt8MultiArray

    from sdac_ros.nodes.messages import WEIGHTS_QOS, pack_weights
    from sdac_ros.nodes.policy_node import random_policy
    from sdac_ros.task import observation_dim

    g = graph
    obs_dim = observation_dim(spec.n_joints, spec.n_legs)
    pub = g.node.create_publisher(UInt8MultiArray, '/sdac/policy_weights', WEIGHTS_QOS)
    g.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, 'weights subscription')
    wrong_obs = pack_weights(random_policy(obs_dim + 3, spec.n_joints).to_bytes(), version=7)
    wrong_width = pack_weights(random_policy(obs_dim, spec.n_joints, preset='paper').to_bytes(),
                               version=8)
    junk = UInt8MultiArray(data=b'\x08' + bytes(63))
    junk.layout.dim = [MultiArrayDimension(label='safetensors', size=64, stride=64),
                       MultiArrayDimension(label='version:9', size=1, stride=1)]
    for msg in (wrong_obs, wrong_width, junk):
        pub.publish(msg)
        g.spin(0.3)
    status = _wait_status(g, ': policy', lambda s: int(s[2]['weights_rejected']) >= 3, 20.0,
                          'three refused weights')
    assert status[0] == 'ok' and int(status[2]['weights_version']) == -1
    assert int(status[2]['weights_applied']) == 0
    log = g.output('policy_node')
    assert log.count('refused new policy weights') >= 3
    # the running policy still drives the robot
    n = len(g.received['joint_commands'])
    g.spin_until(lambda: len(g.received['joint_commands']) > n + 20, 20.0, 'more commands')
    # weights that match the network are applied live
    pub.publish(pack_weights(random_policy(obs_dim, spec.n_joints, seed=1).to_bytes(),
                             version=3))
    status = _wait_status(g, ': policy', lambda s: int(s[2]['weights_applied']) == 1, 20.0,
                          'applied weights')
    assert int(status[2]['weights_version']) == 3
    n = len(g.received['joint_commands'])
    g.spin_until(lambda: len(g.received['joint_commands']) > n + 20, 20.0, 'more commands')
    _assert_commands_safe(g, spec, n)


def test_watchdog_safe_stand_until_the_state_returns(graph, spec):
    from std_srvs.srv import SetBool

    g = graph
    # the module's graph may have had a safe stand already (a > 0.3 s stall of the state
    # stream under load trips the watchdog too): count this pause's own
    before = int(_wait_status(g, ': policy', lambda s: s[0] == 'ok', 20.0,
                              'the policy running')[2]['safe_stands'])
    assert g.call(SetBool, '/sim_bridge_node/pause', SetBool.Request(data=True)).success
    status = _wait_status(g, ': policy', lambda s: s[0] == 'error', 20.0,
                          'the safe stand on /diagnostics')
    assert 'safe stand' in status[1] and status[2]['mode'] == 'safe_stand'
    g.spin(0.8)                                      # > safe_stand_ramp
    # still reported, and the targets have reached the default pose
    status = _latest(g, ': policy')
    assert status[0] == 'error'
    last = np.array(g.received['joint_commands'][-1][1].position)
    np.testing.assert_allclose(last, spec.default_q, atol=1e-9)
    assert 'damped safe stand' in g.output('policy_node')
    n_states = len(g.received['joint_states'])
    assert g.call(SetBool, '/sim_bridge_node/pause', SetBool.Request(data=False)).success
    status = _wait_status(g, ': policy', lambda s: s[0] == 'ok', 20.0,
                          'running again on /diagnostics')
    assert status[2]['mode'] == 'running'
    g.spin_until(lambda: len(g.received['joint_states']) > n_states + 20, 20.0,
                 'the state flowing again')
    assert int(status[2]['safe_stands']) == before + 1
