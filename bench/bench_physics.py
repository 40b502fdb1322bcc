"""Physics throughput: raw MuJoCo vs the vectorised Fleet (both backends, 1 and 2 threads).

    python bench/bench_physics.py [--robots mini_cheetah laikago] [--num-envs 32]
                                  [--steps 100] [--sections physics]

Section 'physics', per robot:
- raw MuJoCo: a Python loop of `mj_step` on the robot's MJCF model (physics steps/s);
- Fleet control steps/s (each = spec.substeps physics steps) for N robots, backend 'loop' and
  'rollout', 1 and 2 threads, printed with the ratio to raw MuJoCo / substeps (the control
  rate a single robot could reach with a bare mj_step loop), per wall second and per CPU
  second of this process (the CPU rate is the fair comparison on a loaded shared machine;
  the 2-thread speed-up needs a second idle core and only shows in the wall rate).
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

from sim_bridge.robot import RobotSpec, known_robots, load_robot, model_spec  # noqa: E402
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


def raw_mujoco_rate(spec: RobotSpec, steps: int = 5000) -> tuple[float, float]:
    """Physics steps per wall second and per CPU second of a Python loop of mj_step on the
    plain model (standing pose with the sway targets)."""
    m = model_spec(spec).compile()   # the MJCF as the robot's YAML has it (a variant's kp)
    d = mujoco.MjData(m)
    jq = [m.jnt_qposadr[m.joint(j).id] for j in spec.joint_names]
    d.qpos[2] = spec.init_height
    d.qpos[jq] = spec.default_q
    mujoco.mj_forward(m, d)
    for k in range(steps // 10):                                # warm-up and settle
        d.ctrl[:] = sway_targets(spec, 1, k // spec.substeps)[0]
        mujoco.mj_step(m, d)
    ctrl = [sway_targets(spec, 1, k)[0] for k in range(steps // spec.substeps + 1)]
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps):
        if k % spec.substeps == 0:
            d.ctrl[:] = ctrl[k // spec.substeps]
        mujoco.mj_step(m, d)
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def fleet_rate(spec: RobotSpec, num_envs: int, num_threads: int, backend: str,
               steps: int = 100, repeat: int = 1) -> float:
    """Fleet control steps per wall second (num_envs × steps / time), best of `repeat`."""
    return fleet_rates(spec, num_envs, [(num_threads, backend)], steps, repeat)[0][0]


def fleet_rates(spec: RobotSpec, num_envs: int, configs: list[tuple[int, str]],
                steps: int = 100, repeat: int = 3) -> list[tuple[float, float]]:
    """Best-of-`repeat` (control steps per wall second, per CPU second) of each
    (num_threads, backend) config.

    The configs are timed in interleaved rounds, so that load from other processes on a
    shared machine hits them alike. CPU seconds count every thread of this process.
    """
    fleets = [Fleet(spec, num_envs=num_envs, num_threads=t, seed=0, backend=b)
              for t, b in configs]
    targets = [sway_targets(spec, num_envs, k) for k in range(steps + 10)]
    wall, cpu = [0.0] * len(fleets), [0.0] * len(fleets)
    for _ in range(repeat):
        for i, fleet in enumerate(fleets):
            fleet.reset()
            for k in range(10):                                 # warm-up
                fleet.step(targets[k])
            t0, c0 = time.perf_counter(), time.process_time()
            for k in range(steps):
                fleet.step(targets[k + 10])
                if fleet.fallen.any():
                    fleet.reset(fleet.fallen)
                fleet.state()
            wall[i] = max(wall[i], num_envs * steps / (time.perf_counter() - t0))
            cpu[i] = max(cpu[i], num_envs * steps / (time.process_time() - c0))
    for fleet in fleets:
        fleet.close()
    return list(zip(wall, cpu))


def physics_section(spec: RobotSpec, args: argparse.Namespace) -> list[str]:
    """Raw MuJoCo vs Fleet (both backends, 1 and 2 threads): printed lines."""
    lines = []
    raws = [raw_mujoco_rate(spec, args.raw_steps) for _ in range(args.repeat)]
    raw, raw_cpu = max(r[0] for r in raws), max(r[1] for r in raws)
    ref, ref_cpu = raw / spec.substeps, raw_cpu / spec.substeps  # control steps/s, one robot
    lines.append(f'{spec.name:13s} raw MuJoCo mj_step loop: {raw:8.0f} physics steps/s '
                 f'(/ {spec.substeps} = {ref:6.0f} control steps/s; per CPU-s {ref_cpu:6.0f})')
    configs = [(threads, backend) for backend in BACKENDS for threads in (1, 2)]
    rates = fleet_rates(spec, args.num_envs, configs, args.steps, args.repeat)
    for (threads, backend), (r, c) in zip(configs, rates):
        label = f'{backend} {threads} thread{"s" if threads > 1 else " "}'
        lines.append(f'{spec.name:13s} fleet N={args.num_envs:<3d} {label:17s}: {r:6.0f} '
                     f'control steps/s ({r * spec.substeps:7.0f} physics/s) = {r / ref:4.2f} x '
                     f'raw/{spec.substeps}; per CPU-s {c:6.0f} = {c / ref_cpu:4.2f} x')
    (r_best, _), (t_best, b_best) = max(zip(rates, configs))
    lines.append(f'{spec.name:13s} fastest (wall): {b_best} with {t_best} thread(s); '
                 f'2 threads vs 1: loop {rates[1][0] / rates[0][0]:4.2f}, rollout '
                 f'{rates[3][0] / rates[2][0]:4.2f}; rollout vs loop per CPU-s (1 thread): '
                 f'{rates[2][1] / rates[0][1]:4.2f}')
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
