"""Process-level tests of the ROS graph: sim_bridge_node ⇄ policy_node as separate processes.

Each test module talks on its own random ROS_DOMAIN_ID (1..100) with discovery limited to
localhost. Children are always stopped in `finally` (SIGINT, then SIGKILL); every wait is
bounded. `RosGraph` is also used by test_policy_node_safety.py.
"""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


class RosGraph:
    """Spawns nodes as child processes and runs an in-process probe node on one domain."""

    def __init__(self, domain_id: int | None = None) -> None:
        self.domain_id = domain_id or random.randint(1, 100)
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(self.domain_id),
                        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
                        OMP_NUM_THREADS='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
        self.env['PYTHONPATH'] = os.pathsep.join(
            [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
        self.procs: list[tuple[str, subprocess.Popen, object]] = []
        self.node = None
        self.context = None
        self.executor = None
        self.received: dict[str, list] = defaultdict(list)

    # ------------------------------------------------------------------ children
    def spawn(self, module: str, name: str, ns: str | None = None,
              **params) -> subprocess.Popen:
        args = [sys.executable, '-m', module, '--ros-args', '-r', f'__node:={name}']
        if ns:
            args += ['-r', f'__ns:={ns}']
        for key, value in params.items():
            if isinstance(value, bool):
                value = 'true' if value else 'false'
            args += ['-p', f'{key}:={value}']
        log = tempfile.TemporaryFile(mode='w+')
        proc = subprocess.Popen(args, env=self.env, cwd=str(ROOT), stdout=log,
                                stderr=subprocess.STDOUT)
        self.procs.append((name, proc, log))
        return proc

    def output(self, name: str) -> str:
        for n, _, log in self.procs:
            if n == name:
                log.flush()
                log.seek(0)
                return log.read()
        raise KeyError(name)

    def stop_child(self, name: str) -> None:
        for n, proc, _ in self.procs:
            if n == name:
                _stop(proc)

    # ------------------------------------------------------------------ probe
    def start_probe(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        self.node = rclpy.create_node('test_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def record(self, topic: str, msg_type, qos=10, key: str | None = None) -> list:
        key = key or topic
        self.node.create_subscription(
            msg_type, topic, lambda m: self.received[key].append((time.monotonic(), m)), qos)
        return self.received[key]

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return
            self.executor.spin_once(timeout_sec=0.02)
            for name, proc, _ in self.procs:
                if proc.poll() is not None:
                    raise AssertionError(f'{name} exited with {proc.returncode} while waiting '
                                         f'for {what}:\n{self.output(name)[-3000:]}')
        raise AssertionError(f'timed out after {timeout} s waiting for {what}; logs:\n'
                             + '\n'.join(f'--- {n}:\n{self.output(n)[-2000:]}'
                                         for n, _, _ in self.procs))

    def call(self, srv_type, name: str, request, timeout: float = 10.0):
        client = self.node.create_client(srv_type, name)
        try:
            self.spin_until(client.service_is_ready, timeout, f'service {name}')
            future = client.call_async(request)
            self.spin_until(future.done, timeout, f'answer of {name}')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def diagnostics(self, suffix: str) -> list[tuple[float, tuple]]:
        """(receive time, (level, message, values)) of statuses whose name ends in suffix."""
        from sdac_ros.nodes.messages import diagnostic_statuses
        out = []
        for stamp, msg in self.received['/diagnostics']:
            for name, status in diagnostic_statuses(msg).items():
                if name.endswith(suffix):
                    out.append((stamp, status))
        return out

    def close(self) -> None:
        import rclpy
        try:
            if self.node is not None:
                self.executor.remove_node(self.node)
                self.node.destroy_node()
            if self.executor is not None:
                self.executor.shutdown(timeout_sec=1.0)
            if self.context is not None:
                rclpy.try_shutdown(context=self.context)
        finally:
            for _, proc, log in self.procs:
                _stop(proc)
                log.close()


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


def stamps_ns(records) -> np.ndarray:
    return np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in records])


def rate_sim_time(records) -> float:
    """Messages per second of sim time (from the header stamps, duplicates removed)."""
    s = np.unique(stamps_ns(records))
    return (len(s) - 1) / ((s[-1] - s[0]) * 1e-9)


@pytest.fixture(scope='module')
def spec():
    from sim_bridge.robot import load_robot
    return load_robot('mini_cheetah')


def test_sim_and_policy_flow_at_50hz_of_sim_time(spec):
    """Separate processes; /cmd_vel in, /joint_states and /joint_commands at 50 Hz sim time."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    g = RosGraph()
    try:
        g.start_probe()
        g.record('/diagnostics', DiagnosticArray)
        g.spawn('sim_bridge.node', 'sim_bridge_node', mode='lockstep')
        g.spawn('sdac_ros.nodes.policy_node', 'policy_node', random_init=True,
                use_sim_time=True)
        # deep queues: the lockstep graph runs far faster than real time, and a loaded
        # machine's probe must not drop states whose commands it then receives
        js = g.record('joint_states', JointState, qos=1000)
        jc = g.record('joint_commands', JointState, qos=1000)
        clock = g.record('/clock', Clock)
        pub = g.node.create_publisher(Twist, 'cmd_vel', 10)
        cmd = Twist()
        cmd.linear.x = 0.5
        # both subscriptions matched (discovery may match one later than the other: commands
        # answering states the probe never heard are not counted)
        g.spin_until(lambda: len(jc) > 5 and len(js) > 5, 60.0, '/joint_commands')
        start = len(js), len(jc)
        # at least 3 s of wall clock and 50 new messages of each (a loaded machine steps
        # the lockstep graph slower, and the count, not the wall time, is what is tested)
        t_min, t_end = time.monotonic() + 3.0, time.monotonic() + 60.0
        while time.monotonic() < t_end and (
                time.monotonic() < t_min or len(js) - start[0] <= 50
                or len(jc) - start[1] <= 50):
            pub.publish(cmd)
            g.spin(0.05)
        js_run, jc_run = js[start[0]:], jc[start[1]:]
        assert len(js_run) > 50 and len(jc_run) > 50
        rate_js, rate_jc = rate_sim_time(js_run), rate_sim_time(jc_run)
        assert abs(rate_js - 50.0) <= 5.0, rate_js
        assert abs(rate_jc - 50.0) <= 5.0, rate_jc
        # every command answers a state: its stamp is a state stamp. Counted from the first
        # state the probe heard: on a loaded machine the states' subscription may match, or
        # its queue be served, later than the commands' (CI saw commands stamped 3.08 s
        # against a first heard state at 4.54 s)
        state_ns = stamps_ns(js)
        answered = stamps_ns(jc_run)
        answered = answered[answered >= state_ns.min()]
        assert answered.size > 25
        assert set(answered) <= set(state_ns)
        q = np.array([m.position for _, m in jc_run])
        assert list(jc_run[-1][1].name) == list(spec.joint_names)
        assert np.all(np.isfinite(q))
        assert np.all(q >= spec.q_lower - 1e-9) and np.all(q <= spec.q_upper + 1e-9)
        assert len(clock) > 0
        # the policy follows the commanded velocity
        g.spin_until(lambda: any(st[2]['command'] == '0.5 0 0'
                                 for _, st in g.diagnostics(': policy')), 10.0,
                     'the /cmd_vel command in the policy diagnostics')
        wall = jc_run[-1][0] - jc_run[0][0]
        sim = (stamps_ns(jc_run)[-1] - stamps_ns(jc_run)[0]) * 1e-9
        print(f'lockstep: {len(jc_run) / wall:.0f} control steps per wall second '
              f'({sim / wall:.1f}× real time)')
    finally:
        g.close()


def test_collect_mode_publishes_consistent_transitions(spec):
    """collect: chunks of L rows with the documented layout, truncation + reset per episode."""
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float32MultiArray

    from sdac_ros.nodes.messages import TRANSITIONS_QOS, unpack_transitions
    from sdac_ros.task import observation_dim

    obs_dim = observation_dim(spec.n_joints, spec.n_legs)
    g = RosGraph()
    try:
        g.start_probe()
        tr = g.record('/sdac/transitions', Float32MultiArray, TRANSITIONS_QOS)
        g.record('/diagnostics', DiagnosticArray)
        g.spawn('sim_bridge.node', 'sim_bridge_node', mode='lockstep', command_source='random',
                seed=3)
        g.spawn('sdac_ros.nodes.policy_node', 'policy_node', random_init=True,
                use_sim_time=True, collect=True, actor_id=5, chunk_length=10,
                episode_length=25,
                # a stall of a loaded CI machine must not cut a chunk short through the
                # safe stand (tested in test_policy_node_safety): this test is the layout
                watchdog_timeout=5.0)
        g.spin_until(lambda: len(tr) >= 8, 90.0, '8 transition chunks')
        rows = []
        for _, msg in tr[:8]:
            actor, arrays = unpack_transitions(msg, obs_dim, spec.n_joints, 3)
            assert actor == 5
            assert arrays['obs'].shape == (10, obs_dim)
            rows.append(arrays)
        cat = {k: np.concatenate([r[k] for r in rows]) for k in rows[0]}
        n = len(cat['reward'])
        assert n == 80
        for k in ('obs', 'action', 'mu_logp', 'reward', 'costs', 'next_obs'):
            assert np.all(np.isfinite(cat[k])), k
        assert np.all(np.abs(cat['action']) <= 1.0)
        assert not cat['terminated'].any()                      # no early termination
        # an episode is truncated every 25 steps (the probe may have missed the first chunks)
        trunc = np.flatnonzero(cat['truncated'])
        assert len(trunc) >= 3
        np.testing.assert_array_equal(np.diff(trunc), 25)
        # consecutive rows chain (s' of a row = s of the next) except across a reset
        for i in range(n - 1):
            if not cat['truncated'][i]:
                np.testing.assert_array_equal(cat['next_obs'][i], cat['obs'][i + 1])
        # the gait clock restarts at the reset: phase cos/sin of the first obs = offsets
        from sdac_ros.task import observation_layout
        ph = observation_layout(spec.n_joints, spec.n_legs)['phase']
        for i in trunc[:-1]:
            first = cat['obs'][i + 1, ph]
            np.testing.assert_allclose(first[0::2], np.cos(spec.gait_phase_offsets), atol=1e-6)
            np.testing.assert_allclose(first[1::2], np.sin(spec.gait_phase_offsets), atol=1e-6)
        # stochastic actions: log-probabilities vary, costs are in their ranges
        assert np.std(cat['mu_logp']) > 0.0
        assert np.all((cat['costs'] >= 0.0) & (cat['costs'] <= 1.0))
        g.spin_until(lambda: any(int(v[1][2].get('resets', 0)) >= 2
                                 for v in g.diagnostics(': robot')), 10.0,
                     'sim_bridge resets in /diagnostics')
    finally:
        g.close()


def test_realtime_mode_runs_at_wall_rate():
    """realtime: the wall timer steps at 50 Hz; sim time ≈ wall time."""
    from sensor_msgs.msg import JointState

    g = RosGraph()
    try:
        g.start_probe()
        g.spawn('sim_bridge.node', 'sim_bridge_node', mode='realtime')
        js = g.record('joint_states', JointState)
        g.spin_until(lambda: len(js) > 5, 60.0, '/joint_states')
        start = len(js)
        g.spin(2.0)
        run = js[start:]
        assert abs(rate_sim_time(run) - 50.0) <= 5.0
        wall = run[-1][0] - run[0][0]
        sim = (stamps_ns(run)[-1] - stamps_ns(run)[0]) * 1e-9
        # paced by the wall clock (lockstep runs ~10x faster); a loaded machine may lag
        assert 0.5 <= sim / wall <= 1.15, (sim, wall)
    finally:
        g.close()


@pytest.mark.parametrize('robot,vx,min_dx,min_z', [
    ('laikago_kp200', 1.0, 2.0, 0.3),   # ≈ 0.76 m/s at a 1 m/s command
    ('cassie', 0.5, 0.2, 0.7),          # the interim policy: ≈ 0.2 m/s at 0.5 m/s
])
def test_shipped_policy_walks_in_the_graph(robot, vx, min_dx, min_z):
    """A shipped policy with non-paper task settings (Laikago: mirroring and the levelling
    term; Cassie: mirroring and the ankle term, all from the policy's metadata) drives the
    simulated robot forward over DDS without a fall: the task settings travel with the
    policy file into policy_node's controller."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry

    g = RosGraph()
    try:
        g.start_probe()
        g.record('/diagnostics', DiagnosticArray)
        g.spawn('sim_bridge.node', 'sim_bridge_node', mode='lockstep', robot=robot)
        # watchdog: a stall of a loaded CI machine must not put the walk into the safe stand
        g.spawn('sdac_ros.nodes.policy_node', 'policy_node', robot=robot, use_sim_time=True,
                watchdog_timeout=5.0)
        odom = g.record('odom', Odometry, qos=1000)
        pub = g.node.create_publisher(Twist, 'cmd_vel', 10)
        cmd = Twist()
        cmd.linear.x = vx

        def sim_time() -> float:
            if not odom:
                return 0.0
            s = odom[-1][1].header.stamp
            return s.sec + s.nanosec * 1e-9

        g.spin_until(lambda: len(odom) > 5, 90.0, '/odom')
        # the lockstep sim runs faster than real time: measure from when policy_node hears
        # the command, not from when the publisher was made (DDS discovery takes a while)
        g.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, 'a cmd_vel subscriber')
        i0, t0 = len(odom), sim_time()
        t_end = time.monotonic() + 120.0
        while sim_time() < t0 + 8.0 and time.monotonic() < t_end:
            pub.publish(cmd)
            g.spin(0.05)
        assert sim_time() >= t0 + 8.0, f'only {sim_time() - t0:.1f} s of sim time in 120 s'
        x = np.array([m.pose.pose.position.x for _, m in odom[i0:]])
        z = np.array([m.pose.pose.position.z for _, m in odom])
        assert x[-1] - x[0] > min_dx, (x[0], x[-1])
        assert z.min() > min_z, z.min()                    # it stayed up
        robot = [st[2] for _, st in g.diagnostics(': robot')]
        assert robot and all(str(v.get('fallen')).lower() == 'false' for v in robot), robot[-1:]
    finally:
        g.close()
