"""Locomotion-task throughput against raw MuJoCo, measured in one run per robot.

For each robot (or those named on the command line):
  raw     MuJoCo physics steps/s: a Python loop of mj_step on the robot's model, standing
          under its position actuators (the upper bound for one core)
  fleet   control steps/s of the Fleet alone, N = 1 (10 substeps of physics + PD + state())
  task    control steps/s of LocomotionEnv, N = 1 (fleet + action filter + observation +
          reward + costs with the Pinocchio CoM)
  ratio   task / (raw / substeps): the target is >= 0.5 for the quadrupeds on one core
  fleet-task N = 16 on 1 and 2 threads: robot control steps/s (16 × env steps/s), the ratio
          against raw / substeps (1 thread, CPU time) and the 2-thread speed-up (wall clock)
Actions are zero (q* = q_ref: the same standing pose as the raw loop, so the physics costs
the same; a fallen robot would be frozen and cost nothing: the fallen fraction is printed).
The machine is shared: every measurement runs in interleaved rounds, the best round counts,
and one-thread measurements use the thread's CPU time (time.thread_time), so processes of
other developers do not count; the 2-thread fleet can only be timed on the wall clock.

Usage: python bench/bench_task.py [robot ...] [--rounds 5] [--seconds 0.3] [--profile]
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a source checkout

from sdac_ros.task import LocomotionEnv  # noqa: E402
from sim_bridge.robot import known_robots, load_robot, model_spec  # noqa: E402

#: half-width of the uniform random actions; 0: the standing pose, as in the raw loop
ACTION_SCALE = 0.0


def _rate(fn, steps_per_call: int, seconds: float, clock=time.perf_counter) -> float:
    """Calls fn repeatedly for about `seconds` of `clock`; returns steps per clock second."""
    steps, t0 = 0, clock()
    while True:
        fn()
        steps += steps_per_call
        dt = clock() - t0
        if dt >= seconds:
            return steps / dt


def _raw_runner(spec):
    """A chunk of 500 mj_step calls on the plain MJCF, robot standing on its actuators."""
    model = model_spec(spec).compile()   # the MJCF as the robot's YAML has it (a variant's kp)
    data = mujoco.MjData(model)
    data.qpos[2] = spec.init_height
    adr = [model.jnt_qposadr[model.joint(n).id] for n in spec.joint_names]
    data.qpos[adr] = spec.default_q
    data.ctrl[:] = spec.default_q
    for _ in range(200):   # settle onto the feet
        mujoco.mj_step(model, data)

    def run() -> None:
        for _ in range(500):
            mujoco.mj_step(model, data)
    return run, 500


def _fleet_runner(env: LocomotionEnv):
    """A chunk of 50 control steps of Fleet.step + Fleet.state alone (targets = q_ref)."""
    env.reset(seed=0)
    target = np.tile(env.spec.default_q, (env.num_envs, 1))

    def run() -> None:
        for _ in range(50):
            env.fleet.step(target)
            env.fleet.state()
    return run, 50


def _task_runner(env: LocomotionEnv, fallen: list):
    """A chunk of 50 LocomotionEnv.step calls with small random actions."""
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-ACTION_SCALE, ACTION_SCALE,
                                            (50, env.num_envs, env.act_dim))

    def run() -> None:
        for a in acts:
            res = env.step(a)
        fallen.append(float(res.info['fallen'].mean()))
    return run, 50


def profile_task(env: LocomotionEnv, steps: int = 2000) -> None:
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-ACTION_SCALE, ACTION_SCALE,
                                            (steps, env.num_envs, env.act_dim))
    prof = cProfile.Profile()
    prof.enable()
    for a in acts:
        env.step(a)
    prof.disable()
    pstats.Stats(prof).sort_stats('tottime').print_stats(18)


def bench_robot(name: str, rounds: int, seconds: float, profile: bool) -> None:
    """Interleaved rounds of every measurement; the best round of each is reported (the
    machine is shared, so the least-disturbed round is the fairest one)."""
    spec = load_robot(name)
    envs = {'task1': LocomotionEnv(spec, num_envs=1, seed=0, num_threads=1),
            't16x1': LocomotionEnv(spec, num_envs=16, seed=0, num_threads=1),
            't16x2': LocomotionEnv(spec, num_envs=16, seed=0, num_threads=2)}
    fallen = {k: [] for k in envs}
    fleet1 = LocomotionEnv(spec, num_envs=1, seed=0, num_threads=1)
    runners = {'raw': _raw_runner(spec), 'fleet1': _fleet_runner(fleet1)}
    runners.update({k: _task_runner(e, fallen[k]) for k, e in envs.items()})
    rates: dict[str, list[float]] = {k: [] for k in runners}
    wall: dict[str, list[float]] = {k: [] for k in ('t16x1', 't16x2')}
    for _ in range(rounds):
        for key, (fn, per_call) in runners.items():
            # one-thread work on CPU time (other processes on the shared machine do not count)
            rates[key].append(_rate(fn, per_call, seconds, time.thread_time)
                              if key != 't16x2' else 0.0)
            if key in wall:
                wall[key].append(_rate(fn, per_call, seconds))
    best = {k: max(v) for k, v in rates.items()}
    if profile:
        profile_task(envs['task1'])
    for e in (*envs.values(), fleet1):
        e.close()
    raw = best['raw']
    per_control = raw / spec.substeps               # control steps/s if only physics cost
    task1, fl1 = best['task1'], best['fleet1']
    print(f'{name}: raw MuJoCo {raw:,.0f} physics steps/s -> {per_control:,.0f} control '
          f'steps/s at {spec.substeps} substeps (best of {rounds} interleaved rounds)')
    print(f'{name}:   N=1  fleet {fl1:,.0f} steps/s (ratio {fl1 / per_control:.2f}); '
          f'task {task1:,.0f} steps/s, ratio {task1 / per_control:.2f} (target >= 0.5), '
          f'task/fleet {task1 / fl1:.2f}, fallen {np.mean(fallen["task1"]):.0%}')
    cpu16 = 16 * best['t16x1']
    print(f'{name}:   N=16 threads=1: {cpu16:,.0f} robot control steps/s (CPU time), '
          f'ratio {cpu16 / per_control:.2f} vs raw/{spec.substeps}, '
          f'fallen {np.mean(fallen["t16x1"]):.0%}')
    w1, w2 = 16 * max(wall['t16x1']), 16 * max(wall['t16x2'])
    print(f'{name}:   N=16 wall clock: threads=1 {w1:,.0f}, threads=2 {w2:,.0f} robot control '
          f'steps/s (2 threads / 1 thread = {w2 / w1:.2f}; '
          f'fallen {np.mean(fallen["t16x2"]):.0%})')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('robots', nargs='*', help='robot names (default: all known)')
    parser.add_argument('--rounds', type=int, default=5, help='interleaved rounds')
    parser.add_argument('--seconds', type=float, default=0.3, help='seconds per measurement')
    parser.add_argument('--profile', action='store_true', help='cProfile the N=1 task step')
    args = parser.parse_args()
    for name in args.robots or known_robots():
        bench_robot(name, args.rounds, args.seconds, args.profile)


if __name__ == '__main__':
    main()
