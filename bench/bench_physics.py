"""Physics throughput: raw MuJoCo vs the vectorised Fleet (both backends, 1 and 2 threads).

    python bench/bench_physics.py [--robots mini_cheetah laikago] [--num-envs 32]
                                  [--steps 100] [--sections physics]

Section 'physics', per robot:
- raw MuJoCo: a Python loop of `mj_step` on the robot's MJCF model (physics steps/s);
- Fleet control steps/s (each = spec.substeps physics steps) for N robots, backend 'loop' and
  'rollout', 1 and 2 threads, printed with the ratio to raw MuJoCo / substeps (the control
  rate a single robot could reach with a bare mj_step loop).
The robots track a slow joint-space sway about the standing pose (so contacts and the solver
do real work); fallen robots are reset so that all N keep being stepped.
All ratios are measured in the same run (best of --repeat interleaved timings).
Other sections can be added to SECTIONS: each is a function (spec, args) -> list of printed
lines.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a source checkout

from sim_bridge.robot import RobotSpec, known_robots, load_robot  # noqa: E402
from sim_bridge.simulator import BACKENDS, Fleet  # noqa: E402

__all__ = ['raw_mujoco_rate', 'fleet_rate', 'fleet_rates', 'sway_targets', 'physics_section',
           'SECTIONS', 'main']


def sway_targets(spec: RobotSpec, num: int, k: int) -> np.ndarray:
    """(num, n) joint targets at control step k: standing pose + a slow per-joint sway, rad."""
    t = k * spec.substeps * spec.timestep                       # control time, s
    phase = np.arange(spec.n_joints) * 0.7 + np.arange(num)[:, None] * 0.3
    amp = 0.05 * (spec.q_upper - spec.q_lower)                  # 5 % of each joint's range
    q = spec.default_q + amp * np.sin(2 * np.pi * 1.5 * t + phase)
    return np.clip(q, spec.q_lower, spec.q_upper)


def raw_mujoco_rate(spec: RobotSpec, steps: int = 5000) -> float:
    """Physics steps/s of a Python loop of mj_step on the plain model (standing pose)."""
    m = mujoco.MjModel.from_xml_path(str(spec.model_path))
    d = mujoco.MjData(m)
    jq = [m.jnt_qposadr[m.joint(j).id] for j in spec.joint_names]
    d.qpos[2] = spec.init_height
    d.qpos[jq] = spec.default_q
    mujoco.mj_forward(m, d)
    for k in range(steps // 10):                                # warm-up and settle
        d.ctrl[:] = sway_targets(spec, 1, k // spec.substeps)[0]
        mujoco.mj_step(m, d)
    ctrl = [sway_targets(spec, 1, k)[0] for k in range(steps // spec.substeps + 1)]
    t0 = time.perf_counter()
    for k in range(steps):
        if k % spec.substeps == 0:
            d.ctrl[:] = ctrl[k // spec.substeps]
        mujoco.mj_step(m, d)
    return steps / (time.perf_counter() - t0)


def fleet_rate(spec: RobotSpec, num_envs: int, num_threads: int, backend: str,
               steps: int = 100, repeat: int = 1) -> float:
    """Fleet control steps/s (robot-steps: num_envs × steps / wall time), best of `repeat`."""
    return fleet_rates(spec, num_envs, [(num_threads, backend)], steps, repeat)[0]


def fleet_rates(spec: RobotSpec, num_envs: int, configs: list[tuple[int, str]],
                steps: int = 100, repeat: int = 3) -> list[float]:
    """Best-of-`repeat` control steps/s of each (num_threads, backend) config.

    The configs are timed in interleaved rounds, so that load from other processes on a
    shared machine hits them alike.
    """
    fleets = [Fleet(spec, num_envs=num_envs, num_threads=t, seed=0, backend=b)
              for t, b in configs]
    targets = [sway_targets(spec, num_envs, k) for k in range(steps + 10)]
    best = [0.0] * len(fleets)
    for _ in range(repeat):
        for i, fleet in enumerate(fleets):
            fleet.reset()
            for k in range(10):                                 # warm-up
                fleet.step(targets[k])
            t0 = time.perf_counter()
            for k in range(steps):
                fleet.step(targets[k + 10])
                if fleet.fallen.any():
                    fleet.reset(fleet.fallen)
                fleet.state()
            best[i] = max(best[i], num_envs * steps / (time.perf_counter() - t0))
    for fleet in fleets:
        fleet.close()
    return best


def physics_section(spec: RobotSpec, args: argparse.Namespace) -> list[str]:
    lines = []
    raw = max(raw_mujoco_rate(spec, args.raw_steps) for _ in range(args.repeat))
    ref = raw / spec.substeps                                   # control steps/s, one robot
    lines.append(f'{spec.name:13s} raw MuJoCo mj_step loop: {raw:9.0f} physics steps/s '
                 f'(/ {spec.substeps} = {ref:7.0f} control steps/s)')
    configs = [(threads, backend) for backend in BACKENDS for threads in (1, 2)]
    rates = fleet_rates(spec, args.num_envs, configs, args.steps, args.repeat)
    for (threads, backend), r in zip(configs, rates):
        label = f'{backend} {threads} thread{"s" if threads > 1 else " "}'
        lines.append(f'{spec.name:13s} fleet N={args.num_envs:<3d} {label:17s}: {r:7.0f} '
                     f'control steps/s ({r * spec.substeps:8.0f} physics steps/s) = '
                     f'{r / ref:4.2f} x raw/{spec.substeps}')
    r_best, (t_best, b_best) = max(zip(rates, configs))
    lines.append(f'{spec.name:13s} fastest: {b_best} with {t_best} thread(s); '
                 f'2 threads vs 1 (loop): {rates[1] / rates[0]:4.2f}, '
                 f'rollout vs loop (1 thread): {rates[2] / rates[0]:4.2f}')
    return lines


# section name → function (spec, args) -> printed lines; other benches add their own
SECTIONS: dict[str, Callable[[RobotSpec, argparse.Namespace], list[str]]] = {
    'physics': physics_section,
}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--robots', nargs='+', default=known_robots())
    p.add_argument('--num-envs', type=int, default=32)
    p.add_argument('--steps', type=int, default=100, help='control steps per fleet timing')
    p.add_argument('--raw-steps', type=int, default=5000, help='physics steps, raw timing')
    p.add_argument('--repeat', type=int, default=3, help='best of this many timings')
    p.add_argument('--sections', nargs='+', default=list(SECTIONS), choices=list(SECTIONS))
    args = p.parse_args(argv)
    for name in args.robots:
        spec = load_robot(name)
        for section in args.sections:
            for line in SECTIONS[section](spec, args):
                print(line, flush=True)


if __name__ == '__main__':
    main()
