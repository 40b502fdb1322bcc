"""Transitions per second reaching train_node in topic mode, against a plain subscriber.

One run, two phases on one random ROS domain (localhost): a publisher in this process sends
pre-packed /sdac/transitions chunks (messages.pack_transitions, L rows of the mini_cheetah
layout) as fast as the reliable QoS lets it, first to a plain counting subscriber process,
then to train_node (collector topic; learning off unless --updates, so the ingest path alone is
timed). Counts come back on /bench/count and train_node's /diagnostics (ingested_messages).

    python bench/bench_transitions.py [--seconds 8] [--chunk 50] [--updates]

Prints the transitions per second of each phase and the ratio train_node / plain subscriber.
The publisher outruns both readers on purpose (reliable, keep last 100: what a reader cannot
take is overwritten), so the received rates are the readers' capacities.
"""
from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

SINK = textwrap.dedent('''
    import rclpy
    from rclpy.node import Node
    from std_msgs.msg import Float32MultiArray, Int64
    from sdac_ros.nodes.messages import TRANSITIONS_QOS
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    rclpy.init()
    node = Node('bench_sink')
    count = [0]
    qos = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(Float32MultiArray, '/sdac/transitions',
                             lambda m: count.__setitem__(0, count[0] + 1), qos)
    pub = node.create_publisher(Int64, '/bench/count', 10)
    node.create_timer(0.2, lambda: pub.publish(Int64(data=count[0])))
    try:
        rclpy.spin(node)
    except BaseException:
        pass
''')


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1', OMP_NUM_THREADS='1')
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT)] + [p for p in env.get('PYTHONPATH', '')
                                                        .split(os.pathsep) if p])
    return env


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=8.0, help='publishing time per phase')
    ap.add_argument('--chunk', type=int, default=50, help='transitions per message')
    ap.add_argument('--updates', action='store_true', help='let train_node learn meanwhile')
    args = ap.parse_args()
    domain = random.randint(101, 200)
    os.environ.update(_env(domain))

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float32MultiArray, Int64

    from sdac_ros.nodes.messages import TRANSITIONS_QOS, pack_transitions
    from sdac_ros.task import observation_dim
    from sim_bridge.robot import load_robot

    spec = load_robot('mini_cheetah')
    D, A, L = observation_dim(spec.n_joints, spec.n_legs), spec.n_joints, args.chunk
    rng = np.random.default_rng(0)
    msg = pack_transitions(0, {
        'obs': rng.normal(size=(L, D)), 'action': rng.uniform(-1, 1, (L, A)),
        'mu_logp': np.zeros(L), 'reward': rng.normal(size=L), 'costs': np.zeros((L, 3)),
        'terminated': np.zeros(L, bool), 'truncated': np.zeros(L, bool),
        'next_obs': rng.normal(size=(L, D))})

    rclpy.init()
    node = rclpy.create_node('bench_transitions')
    pub = node.create_publisher(Float32MultiArray, '/sdac/transitions', TRANSITIONS_QOS)
    counts = {'sink': 0, 'train': 0}
    node.create_subscription(Int64, '/bench/count',
                             lambda m: counts.__setitem__('sink', m.data), 10)

    def on_diag(m):
        for s in m.status:
            if s.name.endswith('train_node: training'):
                values = {kv.key: kv.value for kv in s.values}
                counts['train'] = int(values.get('ingested_messages', 0))

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 50)

    def spin(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.01)

    def phase(key: str, argv: list[str], ready) -> tuple[float, float]:
        log = tempfile.TemporaryFile(mode='w+')
        proc = subprocess.Popen(argv, env=_env(domain), cwd=str(ROOT), stdout=log,
                                stderr=subprocess.STDOUT)
        try:
            end = time.monotonic() + 180.0
            while not (pub.get_subscription_count() >= 1 and ready()):
                if proc.poll() is not None or time.monotonic() > end:
                    log.seek(0)
                    raise RuntimeError(f'{key} did not start:\n{log.read()[-3000:]}')
                spin(0.1)
            start_count, sent = counts[key], 0
            t0 = time.monotonic()
            while time.monotonic() - t0 < args.seconds:
                pub.publish(msg)
                sent += 1
                if sent % 20 == 0:
                    rclpy.spin_once(node, timeout_sec=0.0)
            pub_time = time.monotonic() - t0
            # wait for the last counts (queues drain, the reports come every ≤ 1 s)
            last, stable = -1, 0
            while stable < 8:
                spin(0.25)
                stable = stable + 1 if counts[key] == last else 0
                last = counts[key]
            received = counts[key] - start_count
            drain_time = time.monotonic() - t0 - 0.25 * 8
            return sent * L / pub_time, received * L / max(drain_time, pub_time)
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
            log.close()

    try:
        sink_pub, sink_rx = phase('sink', [sys.executable, '-c', SINK],
                                  lambda: counts['sink'] >= 0)
        with tempfile.TemporaryDirectory() as tmp:
            # key=value form: a '{...}' value on the command line would be parsed as a map
            sdac = ('update_every=4000,random_start_steps=0' if args.updates
                    else 'update_every=1000000000')
            train_argv = [sys.executable, '-m', 'sdac_ros.nodes.train_node', '--ros-args',
                          '-p', 'collector:=topic', '-p', f'run_dir:={tmp}/run',
                          '-p', f'sdac:={sdac}', '-p', 'diagnostics_period:=0.2',
                          '-p', 'num_threads:=1', '-p', 'resume:=false']
            counts['train'] = -1
            train_pub, train_rx = phase('train', train_argv, lambda: counts['train'] >= 0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(f'chunk {L} transitions ({msg.layout.dim[1].size} floats each), {args.seconds:g} s '
          f'per phase, learning {"on" if args.updates else "off"}')
    print(f'plain subscriber : published {sink_pub:10.0f} transitions/s, received '
          f'{sink_rx:10.0f} transitions/s')
    print(f'train_node       : published {train_pub:10.0f} transitions/s, ingested '
          f'{train_rx:10.0f} transitions/s')
    print(f'ratio train_node / plain subscriber: {train_rx / max(sink_rx, 1e-9):.2f}')
    print(f'50 Hz actors one train_node keeps up with: {train_rx / 50.0:.0f} (the publisher '
          'outruns both readers; the excess is overwritten in its keep-last history)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
