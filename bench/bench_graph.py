"""Benchmark of the ROS graph sim_bridge_node ⇄ policy_node (separate processes, lockstep).

Prints, from one run:
1. policy_node compute time per control step (observation + actor forward + target), median
   and p99 over the run, against the 2 ms budget (from the node's /diagnostics);
2. the lockstep graph's control steps per wall second (sim time / wall time × 50 Hz), against
   the ≥ 500 target (10× real time);
3. in collect mode, transitions per second that reach a plain subscriber on /sdac/transitions.

    python bench/bench_graph.py [--seconds 8] [--robot mini_cheetah]
"""
from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BUDGET_MS = 2.0          # policy compute p99 target
TARGET_STEPS = 500.0     # lockstep control steps per wall second (10× real time)


def _spawn(module: str, env: dict, **params) -> subprocess.Popen:
    args = [sys.executable, '-m', module, '--ros-args']
    for key, value in params.items():
        value = ('true' if value else 'false') if isinstance(value, bool) else value
        args += ['-p', f'{key}:={value}']
    return subprocess.Popen(args, env=env, cwd=str(ROOT), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def _stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=5)


class Probe:
    """In-process subscriber: /diagnostics statuses and /sdac/transitions rows."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Float32MultiArray

        from sdac_ros.nodes.messages import TRANSITIONS_QOS, diagnostic_statuses

        self._statuses = diagnostic_statuses
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('bench_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.diag: list[tuple[float, str, dict]] = []
        self.rows: list[tuple[float, int]] = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)
        self.node.create_subscription(Float32MultiArray, '/sdac/transitions', self._on_tr,
                                      TRANSITIONS_QOS)

    def _on_diag(self, msg) -> None:
        now = time.monotonic()
        for name, (_, _, values) in self._statuses(msg).items():
            self.diag.append((now, name, values))

    def _on_tr(self, msg) -> None:
        self.rows.append((time.monotonic(), int(msg.layout.dim[0].size)))

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for(self, suffix: str, key: str, timeout: float) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(n.endswith(suffix) and float(v.get(key, 0) or 0) > 0
                   for _, n, v in self.diag):
                return
            self.executor.spin_once(timeout_sec=0.05)
        raise RuntimeError(f'no {key} > 0 from a {suffix!r} status within {timeout} s')

    def latest(self, suffix: str) -> dict:
        return [v for _, n, v in self.diag if n.endswith(suffix)][-1]

    def sim_rate(self, since: float) -> tuple[float, float]:
        """(control steps per wall second, sim seconds per wall second) after `since`."""
        pts = [(t, float(v['steps']), float(v['sim_time'])) for t, n, v in self.diag
               if n.endswith(': robot') and t >= since]
        (t0, s0, z0), (t1, s1, z1) = pts[0], pts[-1]
        return (s1 - s0) / (t1 - t0), (z1 - z0) / (t1 - t0)

    def close(self) -> None:
        import rclpy
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=8.0, help='measurement window per phase')
    ap.add_argument('--robot', default='mini_cheetah')
    args = ap.parse_args()
    domain = random.randint(1, 100)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               OMP_NUM_THREADS='1', PYTHONPATH=str(ROOT))
    probe = Probe(domain)
    procs: list[subprocess.Popen] = []
    try:
        common = dict(robot=args.robot, diagnostics_period=0.5)
        procs.append(_spawn('sim_bridge.node', env, mode='lockstep', **common))
        policy = _spawn('sdac_ros.nodes.policy_node', env, random_init=True, use_sim_time=True,
                        **common)
        procs.append(policy)
        probe.wait_for(': policy', 'steps', 90.0)
        probe.spin(1.0)                                        # warm-up
        t0 = time.monotonic()
        probe.spin(args.seconds)
        steps, rtf = probe.sim_rate(t0)
        pol = probe.latest(': policy')
        median, p99 = float(pol['compute_median_ms']), float(pol['compute_p99_ms'])
        print(f'policy_node compute per step (obs + actor + target): median {median:.3f} ms, '
              f'p99 {p99:.3f} ms; p99 / {BUDGET_MS:g} ms budget = {p99 / BUDGET_MS:.2f}')
        print(f'lockstep graph: {steps:.0f} control steps per wall second = {rtf:.1f}x real '
              f'time; / {TARGET_STEPS:g} target = {steps / TARGET_STEPS:.2f}')

        _stop([policy])
        procs.remove(policy)
        procs.append(_spawn('sdac_ros.nodes.policy_node', env, random_init=True,
                            use_sim_time=True, collect=True, chunk_length=50, **common))
        end = time.monotonic() + 90.0
        while not probe.rows and time.monotonic() < end:
            probe.spin(0.2)
        if not probe.rows:
            raise RuntimeError('no transitions within 90 s')
        probe.spin(1.0)
        t0 = time.monotonic()
        first = len(probe.rows)
        probe.spin(args.seconds)
        got = [r for t, r in probe.rows[first:]]
        wall = time.monotonic() - t0
        c_steps, _ = probe.sim_rate(t0)
        rate = sum(got) / wall
        print(f'collect mode: {rate:.0f} transitions per second at a subscriber on '
              f'/sdac/transitions ({len(got)} chunks); / lockstep steps {c_steps:.0f} per '
              f'second = {rate / c_steps:.2f}; / deploy-mode steps = {rate / steps:.2f}')
    finally:
        _stop(procs)
        probe.close()


if __name__ == '__main__':
    main()
