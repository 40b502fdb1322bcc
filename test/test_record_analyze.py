"""record_node and analyze: bag I/O, series/metrics by hand, plots, and a recorded run of
the real sim_bridge_node + policy_node read back with rosbags and analysed.

Process-level tests talk on a random ROS_DOMAIN_ID of this module (101..200) with discovery
limited to localhost; children are stopped in `finally`, every wait is bounded.
"""
from __future__ import annotations

import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOMAIN_ID = random.Random(os.getpid() ^ time.time_ns()).randint(101, 200)


def _env() -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
               OMP_NUM_THREADS='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
    env['PYTHONPATH'] = os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
    return env


# ------------------------------------------------------------------------ bag I/O (no DDS)
def test_message_definition_of_standard_types_matches_rclpy():
    """The msgdef + RIHS01 hash stored per topic are those ROS 2 Jazzy computes."""
    from sdac_ros.analysis.bag import message_definition

    msgdef, rihs = message_definition('sensor_msgs/JointState')
    assert msgdef.startswith('std_msgs/Header header\nstring[] name')
    assert 'MSG: std_msgs/Header' in msgdef and 'MSG: builtin_interfaces/Time' in msgdef
    # rclpy's hash of sensor_msgs/msg/JointState (Jazzy), as get_publishers_info_by_topic
    # reports it
    assert rihs == 'RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e'
    with pytest.raises(ValueError, match='bad message type'):
        message_definition('JointState')


def test_message_definition_of_a_type_from_an_ament_prefix(tmp_path, monkeypatch):
    """Non-standard types are read from <prefix>/share/<pkg>/msg/<Name>.msg (with nesting)."""
    from sdac_ros.analysis import bag

    share = tmp_path / 'share'
    (share / 'my_msgs' / 'msg').mkdir(parents=True)
    (share / 'my_msgs' / 'msg' / 'Inner.msg').write_text('float64 x\n')
    (share / 'my_msgs' / 'msg' / 'Outer.msg').write_text(
        'std_msgs/Header header\nmy_msgs/Inner[] items\nint32 count\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    bag.message_definition.cache_clear()
    msgdef, rihs = bag.message_definition('my_msgs/msg/Outer')
    assert 'my_msgs/Inner[] items' in msgdef and 'MSG: my_msgs/Inner' in msgdef
    assert rihs.startswith('RIHS01_') and len(rihs) == len('RIHS01_') + 64
    with pytest.raises(KeyError, match='no message definition for my_msgs/msg/Missing'):
        bag.message_definition('my_msgs/msg/Missing')
    bag.message_definition.cache_clear()


def test_adapted_qos_and_metadata_qos():
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
    from rosbags.interfaces import QosDurability, QosReliability

    from sdac_ros.nodes.record_node import adapted_qos, profile_to_rosbags

    rel = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    be = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert adapted_qos([rel], 50).reliability == ReliabilityPolicy.RELIABLE
    assert adapted_qos([rel], 50).depth == 50
    assert adapted_qos([rel, be], 50).reliability == ReliabilityPolicy.BEST_EFFORT
    assert adapted_qos([latched], 5).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert adapted_qos([latched, rel], 5).durability == DurabilityPolicy.VOLATILE
    assert adapted_qos([], 5).reliability == ReliabilityPolicy.BEST_EFFORT  # matches any
    q = QoSProfile(depth=7, history=HistoryPolicy.KEEP_LAST,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL,
                   deadline=Duration(seconds=1, nanoseconds=500))
    rq = profile_to_rosbags(q)
    assert rq.depth == 7 and rq.reliability == QosReliability.RELIABLE
    assert rq.durability == QosDurability.TRANSIENT_LOCAL
    assert (rq.deadline.sec, rq.deadline.nsec) == (1, 500)


def test_record_node_helpers():
    from datetime import datetime

    from sensor_msgs.msg import JointState

    from sdac_ros.nodes.record_node import default_output, import_message_type

    assert import_message_type('sensor_msgs/msg/JointState') is JointState
    assert import_message_type('sensor_msgs/JointState') is JointState
    for bad in ('JointState', 'no_such_pkg/msg/X', 'sensor_msgs/msg/NoSuchType'):
        with pytest.raises(ValueError):
            import_message_type(bad)
    assert default_output(datetime(2024, 5, 6, 7, 8, 9)) == str(Path('bags')
                                                                / 'sdac_20240506_070809')


def _joint_state(stamp_ns: int, names, pos, vel=(), eff=()):
    from sensor_msgs.msg import JointState

    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(stamp_ns), 10**9)
    m.name = list(names)
    m.position = [float(v) for v in pos]
    m.velocity = [float(v) for v in vel]
    m.effort = [float(v) for v in eff]
    return m


def _cdr_joint_state(stamp_ns: int, names, pos) -> bytes:
    """CDR bytes of a JointState as a DDS reader delivers them (rosbags' serializer; rclpy's
    serialize_message pads the buffer, which strict CDR readers reject)."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    Time = store.types['builtin_interfaces/msg/Time']
    Header = store.types['std_msgs/msg/Header']
    JointState = store.types['sensor_msgs/msg/JointState']
    sec, nsec = divmod(int(stamp_ns), 10**9)
    msg = JointState(header=Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=''),
                     name=list(names), position=np.asarray(pos, dtype=np.float64),
                     velocity=np.zeros(0), effort=np.zeros(0))
    return bytes(store.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))


def test_bag_writer_round_trip(tmp_path):
    """CDR bytes → BagWriter → rosbags reads the same values; metadata as rosbag2 9."""
    from rosbags.typesys import Stores, get_typestore

    from sdac_ros.analysis.bag import BagWriter, bag_topics, read_topics

    path = tmp_path / 'bag'
    w = BagWriter(path)
    w.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    w.add_topic('/cmd_vel', 'geometry_msgs/Twist')
    for k in range(5):
        w.write('/joint_states', 1000 + k, _cdr_joint_state(k * 20_000_000, ['a', 'b'], [k, -k]))
    store = get_typestore(Stores.ROS2_JAZZY)
    V3, Twist = store.types['geometry_msgs/msg/Vector3'], store.types['geometry_msgs/msg/Twist']
    tw = Twist(linear=V3(x=0.75, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0))
    w.write('/cmd_vel', 999, bytes(store.serialize_cdr(tw, 'geometry_msgs/msg/Twist')))
    with pytest.raises(KeyError):
        w.write('/nope', 1, b'')
    w.close()
    w.close()                                   # idempotent
    with pytest.raises(FileExistsError):
        BagWriter(path)
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == 6
    assert (path / 'bag.mcap').read_bytes()[:8] == b'\x89MCAP0\r\n'
    hashes = {t['topic_metadata']['name']: t['topic_metadata']['type_description_hash']
              for t in meta['topics_with_message_count']}
    assert all(h.startswith('RIHS01_') for h in hashes.values())
    topics = bag_topics(path)
    assert topics['/joint_states'].count == 5 and topics['/cmd_vel'].count == 1
    assert topics['/cmd_vel'].msgtype == 'geometry_msgs/msg/Twist'
    data = read_topics(path)
    assert [t for t, _ in data['/joint_states']] == [1000, 1001, 1002, 1003, 1004]
    assert list(data['/joint_states'][3][1].position) == [3.0, -3.0]
    assert data['/cmd_vel'][0][1].linear.x == 0.75


# --------------------------------------------------------------------- series and metrics
def _fake_run(T: int = 200, dt_ns: int = 20_000_000, names=('j0', 'j1'), feet=('L', 'R')):
    """Recorded-looking messages of a 2-joint, 2-leg robot walking at vx = 0.5 + noise."""
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Imu

    rng = np.random.default_rng(0)
    topics: dict[str, list] = {k: [] for k in
                               ('/odom', '/imu/data', '/joint_states', '/foot_contacts',
                                '/cmd_vel')}
    vx = 0.5 + 0.1 * rng.standard_normal(T)
    for k in range(T):
        st, rx = k * dt_ns, 10**12 + k * dt_ns + 1000
        od = Odometry()
        od.header.stamp.sec, od.header.stamp.nanosec = divmod(st, 10**9)
        od.pose.pose.position.x = 0.01 * k
        od.pose.pose.position.z = 0.3
        od.pose.pose.orientation.w = 1.0
        od.twist.twist.linear.x = float(vx[k])
        imu = Imu()
        imu.header.stamp = od.header.stamp
        imu.orientation.w = 1.0
        imu.angular_velocity.z = 0.2
        # joints published in reverse order: the series reorders them
        js = _joint_state(st, names[::-1], [2.0, 1.0], [0.2, 0.1], [20.0, 10.0])
        fc = _joint_state(st, feet, [1.0 if k % 10 < 5 else 0.0, 1.0])
        for topic, msg in (('/odom', od), ('/imu/data', imu), ('/joint_states', js),
                           ('/foot_contacts', fc)):
            topics[topic].append((rx, msg))
        if k % 50 == 0:
            tw = Twist()
            tw.linear.x = 0.5 if k < 100 else 1.0
            topics['/cmd_vel'].append((rx - 500, tw))
    # a heartbeat repeat of the last state (same stamp) must not add a sample
    topics['/odom'].append((rx + 5, topics['/odom'][-1][1]))
    return topics, vx


def test_build_series_joins_by_stamp_and_holds_commands():
    from sdac_ros.analysis.series import build_series

    topics, vx = _fake_run()
    s = build_series(topics, ('j0', 'j1'), ('L', 'R'))
    assert len(s) == 200 and s.has_contacts and s.has_command
    np.testing.assert_allclose(s.t[:3], [0.0, 0.02, 0.04])
    np.testing.assert_allclose(s.state.joint_pos[0], [1.0, 2.0])     # reordered
    np.testing.assert_allclose(s.state.joint_torque[0], [10.0, 20.0])
    np.testing.assert_allclose(s.state.base_lin_vel[:, 0], vx)
    assert s.state.foot_contact[:5, 0].all() and not s.state.foot_contact[5:10, 0].any()
    # zero-order hold of /cmd_vel on receive time: 0.5 until sample 100, then 1.0
    np.testing.assert_allclose(s.command[:100, 0], 0.5)
    np.testing.assert_allclose(s.command[100:, 0], 1.0)
    with pytest.raises(ValueError, match='need /odom'):
        build_series({'/odom': topics['/odom']}, ('j0', 'j1'), ('L', 'R'))
    with pytest.raises(ValueError, match='lack'):
        build_series(topics, ('j0', 'jX'), ('L', 'R'))


def test_episode_starts_and_gait_time():
    from sdac_ros.analysis.series import episode_starts, gait_time

    stamps = np.array([0, 20, 40, 60, 80, 2000, 2020, 2040], dtype=np.int64) * 1_000_000
    pos = np.zeros((8, 3))
    pos[3:] = [1.0, 0.0, 0.0]                 # a reset teleports the base between 2 and 3
    starts = episode_starts(stamps, pos)
    np.testing.assert_array_equal(starts, [0, 3, 5])   # jump at 3, stamp gap at 5
    np.testing.assert_allclose(gait_time(stamps, starts),
                               [0, 0.02, 0.04, 0, 0.02, 0, 0.02, 0.04])


def test_tracking_fall_and_summary_by_hand():
    from sdac_ros.analysis.metrics import (fall_indicator, markdown_table, rms,
                                           tracking_errors)
    from sdac_ros.analysis.series import build_series

    topics, vx = _fake_run()
    s = build_series(topics, ('j0', 'j1'), ('L', 'R'))
    cmd = np.where(np.arange(200) < 100, 0.5, 1.0)
    err = tracking_errors(s)
    assert math.isclose(err['rms_vx'], math.sqrt(np.mean((vx - cmd) ** 2)), rel_tol=1e-12)
    assert math.isclose(err['rms_wz'], 0.2, rel_tol=1e-12)            # ω_z 0.2, command 0
    assert rms(np.array([3.0, -4.0])) == math.sqrt(12.5)
    # settle: the first second is left out
    assert math.isclose(tracking_errors(s, settle_s=1.0)['rms_vx'],
                        math.sqrt(np.mean((vx[50:] - cmd[50:]) ** 2)), rel_tol=1e-12)
    fell, t_fall = fall_indicator(s, fall_height=0.15)
    assert not fell and math.isnan(t_fall)
    fell, t_fall = fall_indicator(s, fall_height=0.35)           # base z 0.3 < 0.35
    assert fell and t_fall == 0.0
    s.state.base_quat[120:] = [0.0, 1.0, 0.0, 0.0]               # upside down from 2.4 s
    fell, t_fall = fall_indicator(s, fall_height=0.15)
    assert fell and math.isclose(t_fall, 2.4)
    table = markdown_table(['a', 'b'], [['x', 1.5], ['y', float('nan')]])
    assert table.splitlines()[0].startswith('| a') and 'n/a' in table


def test_run_costs_with_the_task_code():
    """C1/C2/C3 of a run equal the task's `costs` on the joined states (stub CoM)."""
    from types import SimpleNamespace

    from sdac_ros.analysis.metrics import gait_contacts, run_costs
    from sdac_ros.analysis.series import build_series
    from sdac_ros.task import TaskConfig, central_phases, planned_contact

    topics, _ = _fake_run()
    s = build_series(topics, ('j0', 'j1'), ('L', 'R'))
    spec = SimpleNamespace(name='two_leg', gait_phase_offsets=np.array([0.0, math.pi]),
                           tilt_threshold=math.radians(15.0), com_height_threshold=0.25,
                           fall_height=0.15)
    com_z = np.where(np.arange(200) < 50, 0.2, 0.3)             # CoM low for the first 50
    com_fn = lambda state: np.c_[np.zeros((state.num, 2)), com_z]  # noqa: E731
    cfg = TaskConfig()
    c = run_costs(s, spec, cfg, com_fn)
    assert c.shape == (200, 3)
    np.testing.assert_array_equal(c[:, 0], 0.0)                 # upright
    np.testing.assert_array_equal(c[:, 1], (com_z <= 0.25).astype(float))
    xi = planned_contact(central_phases(s.t, spec.gait_phase_offsets, cfg.gait_frequency))
    xi_hat = np.where(s.state.foot_contact, -1.0, 1.0)
    np.testing.assert_allclose(c[:, 2], (1 - xi * xi_hat).sum(axis=1) / 4.0)
    g = gait_contacts(s, spec.gait_phase_offsets, cfg.gait_frequency)
    np.testing.assert_array_equal(g.planned, xi < 0)
    # a run is scored by eq. 20's C1, not by a training surrogate of it: leaning 10°
    s.state.base_quat[:] = [math.cos(math.radians(5.0)), math.sin(math.radians(5.0)), 0.0, 0.0]
    ramp = TaskConfig(tilt_cost_ramp_deg=10.0)
    np.testing.assert_array_equal(run_costs(s, spec, ramp, com_fn)[:, 0], 0.0)
    from sdac_ros.task import costs
    trained = costs(s.state, g.gait_t, com_z, spec.gait_phase_offsets, spec.tilt_threshold,
                    spec.com_height_threshold, ramp)
    np.testing.assert_allclose(trained[:, 0], 0.5, atol=1e-9)    # (10° − 5°)/10°


def test_plots_write_pngs(tmp_path):
    from sdac_ros.analysis import plots

    t = np.arange(100) * 0.02
    v = np.c_[np.sin(t), np.zeros((100, 2))]
    cmd = np.c_[np.ones(100), np.zeros(100), 0.1 * np.ones(100)]
    stance = np.c_[np.arange(100) % 10 < 5, np.arange(100) % 10 >= 5]
    files = [
        plots.plot_velocity_tracking(t, v, v, cmd, tmp_path / 'v.png'),
        plots.plot_cost_rates(t, np.c_[stance, stance[:, :1]].astype(float), [0.1, 0.1, 0.4],
                              ['a', 'b', 'c'], tmp_path / 'c.png'),
        plots.plot_gait_diagram(t, stance, ~stance, ['L', 'R'], tmp_path / 'g.png'),
    ]
    for f in files:
        assert f.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert plots.stance_intervals(t[:10], stance[:10, 0], 0.02) == [(0.0, 0.1)]
    np.testing.assert_allclose(plots.moving_average(np.arange(5.0), 2), [0, 0.5, 1.5, 2.5, 3.5])
    np.testing.assert_allclose(plots.running_mean(np.arange(4.0)), [0, 0.5, 1, 1.5])


def test_analyze_training_log(tmp_path, capsys):
    """A progress.csv (+ eval.csv) gives learning_curves.png and summary.md."""
    from sdac_ros.nodes.analyze import main

    run = tmp_path / 'run'
    run.mkdir()
    rows = ['steps,updates,rounds,time,reward_per_step,fall_rate,cost_tilt,cost_com_height,'
            'cost_contact_timing,loss_critic,step/trust_region,step/recovery']
    # policy steps: row 1 none (warm-up), rows 2-4 reward steps, rows 5-10 recovery
    kinds = [',0,0'] + [',1,0'] * 3 + [',0,1'] * 6
    for k in range(1, 11):
        rows.append(f'{k * 1000},{k},{k},{k * 6.0},{-1 + 0.05 * k},0.0,{0.05 / k},{0.01},'
                    f'{0.5 - 0.005 * k},0.1' + kinds[k - 1])
    (run / 'progress.csv').write_text('\n'.join(rows) + '\n')
    (run / 'eval.csv').write_text('steps,mean_return,rms_vx,fall_rate,cost_tilt,'
                                  'cost_com_height,cost_contact_timing,limits_met\n'
                                  '5000,-120.5,0.4,0.0,0.01,0.0,0.45,False\n'
                                  '10000,-80.0,0.3,0.0,0.0,0.0,0.39,True\n')
    assert main([str(run)]) == 0
    out = capsys.readouterr().out
    assert (run / 'analysis' / 'learning_curves.png').is_file()
    summary = (run / 'analysis' / 'summary.md').read_text()
    assert summary in out
    assert 'cost rate contact_timing' in summary and 'OVER' in summary    # 0.45 > 0.4
    assert 'eval mean_return' in summary and '-80' in summary
    # 6 recovery steps among the 9 rows with a policy step; the last row (10 % tail) is one
    share = {line.split('|')[1].strip(): line.split('|')[2].strip()
             for line in summary.splitlines() if 'recovery share' in line}
    assert share == {'recovery share of policy steps (all rows)': '0.6667',
                     'recovery share of policy steps (last 1 rows)': '1'}, share
    assert main([str(tmp_path / 'nothing_here')]) == 2
    assert main([str(run / 'progress.csv'), '--cost-limits', '0.1']) == 2   # 1 limit, 3 costs

    # a log whose later rows count every update of the round (round/<kind>, as the trainer
    # writes since session 28): rows 1-5 one-hot as above (1 recovery, 3 reward steps), rows
    # 6-10 with 2 reward and 6 recovery steps each: (1 + 30) / (4 + 40), the last row 6 / 8
    lines = [rows[0] + ',round/trust_region,round/recovery']
    lines += [r + ',,' for r in rows[1:6]] + [r + ',2,6' for r in rows[6:]]
    (run / 'progress.csv').write_text('\n'.join(lines) + '\n')
    assert main([str(run)]) == 0
    summary = (run / 'analysis' / 'summary.md').read_text()
    share = {line.split('|')[1].strip(): line.split('|')[2].strip()
             for line in summary.splitlines() if 'recovery share' in line}
    assert share == {'recovery share of policy steps (all rows)': '0.7045',
                     'recovery share of policy steps (last 1 rows)': '0.75'}, share


# ------------------------------------------------------------------ a recorded run (DDS)
def _stop(proc: subprocess.Popen, sig=signal.SIGINT, timeout: float = 15.0) -> int:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    return proc.returncode


def _read(log) -> str:
    log.flush()
    log.seek(0)
    return log.read()


def _wait_for(predicate, timeout: float, what: str, procs=()) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        for name, proc, log in procs:
            if proc.poll() is not None:
                raise AssertionError(f'{name} exited with {proc.returncode} while waiting for '
                                     f'{what}:\n{_read(log)[-3000:]}')
        time.sleep(0.2)
    raise AssertionError(f'timed out after {timeout} s waiting for {what}:\n'
                         + '\n'.join(f'--- {n}:\n{_read(lg)[-2000:]}' for n, _, lg in procs))


@pytest.fixture(scope='module')
def recorded_bag(tmp_path_factory):
    """Record sim_bridge_node + policy_node (lockstep, random commands) with record_node,
    stopped with SIGINT; returns (bag path, record_node log)."""
    bag = tmp_path_factory.mktemp('rec') / 'run_bag'
    env = _env()
    procs = []

    def spawn(name, module, *params):
        log = tempfile.TemporaryFile(mode='w+')
        args = [sys.executable, '-m', module, '--ros-args', '-r', f'__node:={name}']
        for p in params:
            args += ['-p', p]
        proc = subprocess.Popen(args, env=env, cwd=str(ROOT), stdout=log,
                                stderr=subprocess.STDOUT)
        procs.append((name, proc, log))
        return proc, log

    try:
        rec, rec_log = spawn('record_node', 'sdac_ros.nodes.record_node', f'output:={bag}',
                             'discovery_period:=0.2')
        spawn('sim_bridge_node', 'sim_bridge.node', 'mode:=lockstep', 'command_source:=random',
              'seed:=1')
        spawn('policy_node', 'sdac_ros.nodes.policy_node', 'random_init:=true',
              'use_sim_time:=true')
        # every topic found, and the policy has been driving the robot for a while
        _wait_for(lambda: _read(rec_log).count(': recording /') >= 8, 120.0,
                  'record_node to subscribe to the 8 topics', procs)
        _wait_for(lambda: 'running the policy' in _read(procs[2][2]), 120.0,
                  'policy_node to run', procs)
        time.sleep(6.0)
        code = _stop(rec, signal.SIGINT)
        text = _read(rec_log)
        assert code == 0, text
        yield bag, text
    finally:
        for _, proc, log in procs:
            _stop(proc)
            log.close()


def test_record_node_bag_is_readable_after_sigint(recorded_bag):
    from sdac_ros.analysis.bag import bag_topics, read_topics

    bag, log = recorded_bag
    assert 'wrote' in log
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == [f'{bag.name}.mcap']
    topics = bag_topics(bag)
    expected = {'/joint_states': 'sensor_msgs/msg/JointState', '/imu/data': 'sensor_msgs/msg/Imu',
                '/odom': 'nav_msgs/msg/Odometry', '/foot_contacts': 'sensor_msgs/msg/JointState',
                '/cmd_vel': 'geometry_msgs/msg/Twist',
                '/joint_commands': 'sensor_msgs/msg/JointState',
                '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
                '/clock': 'rosgraph_msgs/msg/Clock'}
    assert {k: v.msgtype for k, v in topics.items()} == expected
    for name in ('/joint_states', '/odom', '/imu/data', '/foot_contacts', '/joint_commands',
                 '/clock'):
        assert topics[name].count >= 50, (name, topics[name].count)
    assert topics['/diagnostics'].count >= 1
    # the offered QoS and the publisher's type hash are in the metadata (ros2 bag info/play)
    for t in meta['topics_with_message_count']:
        md = t['topic_metadata']
        assert md['type_description_hash'].startswith('RIHS01_')
        assert md['serialization_format'] == 'cdr'
    data = read_topics(bag, ['/joint_states', '/joint_commands'])
    js = data['/joint_states'][-1][1]
    assert len(js.name) == len(js.position) > 0
    t = [t for t, _ in data['/joint_states']]
    assert t == sorted(t)


def test_analyze_bag_makes_plots_and_summary(recorded_bag, tmp_path):
    bag, _ = recorded_bag
    out = tmp_path / 'analysis'
    proc = subprocess.run([sys.executable, '-m', 'sdac_ros.nodes.analyze', str(bag), '--out',
                           str(out)], env=_env(), cwd=str(ROOT), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    for name in ('velocity_tracking.png', 'cost_rates.png', 'gait_diagram.png', 'summary.md'):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    summary = (out / 'summary.md').read_text()
    assert summary in proc.stdout
    for key in ('RMS error vx', 'RMS error wz', 'cost rate tilt', 'cost rate com_height',
                'cost rate contact_timing', 'fell', '/joint_states'):
        assert key in summary, key
    assert 'mini_cheetah' in summary               # found from the /diagnostics hardware_id
    # every cost rate is a number in [0, 1] (recomputed, not missing)
    for line in summary.splitlines():
        if line.startswith('| cost rate'):
            value = float(line.split('|')[2])
            assert 0.0 <= value <= 1.0, line
