"""Policy probe: how fast does a policy go at each command, and where does its training fleet fall?

Not a speed benchmark: the two tables a trainer wants next to `sdac-eval`'s single RMS figure.

1. Speeds (deterministic actions, as `sdac-eval` runs them): for each fixed command
   v_x ∈ --commands (v_y = ω_z = 0), --num-robots robots run --steps control steps; the table
   shows the mean base v_x over the last 60 % of the episode while the robots stand (a fallen
   robot is frozen with the velocity it fell at, which is not a walking speed), and how many
   robots fell. An RMS of 0.45 may be "slow at both ends" or "never backwards": this tells
   which.
2. Falls under exploration (the policy's own σ, as the training fleet acts): --fleet robots
   with commands drawn from the robot's training ranges (the task's focus ranges off); the
   table shows the fall rate per v_x bin, and each fall's command, control step and the
   base's roll / pitch (deg) and height (m) at that step, and for how many steps before it
   the base leaned more than 8° (against how often the robots that stayed up lean that far:
   what a graded tilt cost, `task.tilt_cost_ramp_deg`, lets the cost critics see). The
   trust-region step is a recovery step whenever the fleet's falls push a cost estimate
   over its limit, so this is where learning stalls (docs/sessions/2026-12-15-session11.md).

Options for "what if" probes: --task KEY=VALUE overrides a task setting of the policy's card
(e.g. attitude_gains=[6,0.6,6,0.6]), --log-std X sets the fleet's exploration σ = e^X.

Usage: python bench/probe_policy.py POLICY [--commands=-1,-0.5,0,0.5,1,1.5,2]
       [--num-robots 4] [--fleet 64] [--steps 500] [--seed 7] [--task KEY=VALUE ...]
       [--log-std X]
"""
from __future__ import annotations

import argparse

import numpy as np
import torch

from sdac_ros.agent import Policy
from sdac_ros.task import LocomotionEnv, TaskConfig, tilt_cos
from sdac_ros.training.cli import parse_assignments
from sim_bridge.robot import load_policy_robot


def _roll_pitch_deg(quat: np.ndarray) -> tuple[float, float]:
    """Roll and pitch (deg) of a (w, x, y, z) world ← base quaternion (ZYX Euler angles)."""
    w, x, y, z = quat
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return float(np.degrees(roll)), float(np.degrees(pitch))


def _task(policy: Policy, steps: int, task_set: dict, **over) -> TaskConfig:
    """The policy's own task settings (its card's), with --task, the episode length and over."""
    task = dict(policy.info.get('task', {}))
    task.update(task_set)
    task.update(episode_length=steps, command_focus_fraction=0.0, **over)
    return TaskConfig(**task)


def speeds(policy: Policy, commands: list[float], n: int, steps: int, seed: int,
           task_set: dict) -> list[tuple[float, float | None, int]]:
    """Prints the speed table; returns its rows (command, mean v_x of the standing robots or
    None when all fell, robots fallen)."""
    # as sdac-eval runs them: the task as scored (no training pushes)
    cfg = _task(policy, steps, task_set, resample_commands=False).for_evaluation()
    env = LocomotionEnv(load_policy_robot(policy.info), num_envs=n * len(commands), config=cfg,
                        seed=seed)
    try:
        env.reset(seed=seed)
        cmd = np.zeros((env.num_envs, 3))
        cmd[:, 0] = np.repeat(commands, n)
        env.set_commands(cmd)
        obs = env.observe()
        start = int(0.4 * steps)                     # skip the start-up transient
        v_sum = np.zeros(env.num_envs)
        live_steps = np.zeros(env.num_envs)
        fell = np.zeros(env.num_envs, dtype=bool)
        for k in range(steps):
            res = env.step(policy.act(obs, deterministic=True))
            obs = res.obs
            fell |= res.info['fallen']
            if k >= start:   # a fallen robot is frozen with its velocity at the fall: skip it
                up = ~res.info['fallen']
                v_sum[up] += env.last_state.base_lin_vel[up, 0]
                live_steps[up] += 1
    finally:
        env.close()
    print(f'speeds (deterministic, {n} robots per command, mean v_x over steps {start}-{steps} '
          'while standing):')
    print('| v_x command (m/s) | mean v_x (m/s) | fell |')
    print('|---|---|---|')
    rows = []
    for i, c in enumerate(commands):
        s = slice(i * n, (i + 1) * n)
        total = live_steps[s].sum()
        mean = float(v_sum[s].sum() / total) if total else None
        rows.append((float(c), mean, int(fell[s].sum())))
        shown = f'{mean:+.2f}' if mean is not None else 'n/a (all fell)'
        print(f'| {c:+.2f} | {shown} | {int(fell[s].sum())} of {n} |')
    return rows


def falls(policy: Policy, n: int, steps: int, seed: int, task_set: dict) -> None:
    env = LocomotionEnv(load_policy_robot(policy.info), num_envs=n,
                        config=_task(policy, steps, task_set), seed=seed)
    gen = torch.Generator().manual_seed(seed)
    events = []
    tilt = np.zeros((steps, n))            # angle between base z and world z, deg
    try:
        obs = env.reset(seed=seed)
        cmd = env.commands.copy()
        fell = np.zeros(n, dtype=bool)
        for k in range(steps):
            res = env.step(policy.act(obs, deterministic=False, generator=gen))
            obs = res.obs
            tilt[k] = np.degrees(np.arccos(np.clip(tilt_cos(env.last_state.base_quat), -1, 1)))
            for i in np.flatnonzero(res.info['fallen'] & ~fell):
                roll, pitch = _roll_pitch_deg(env.last_state.base_quat[i])
                events.append((cmd[i], k, roll, pitch, float(env.last_state.base_pos[i, 2]),
                               _lean_lead(tilt[:k + 1, i], LEAN_DEG)))
            fell |= res.info['fallen']
    finally:
        env.close()
    print(f'\nfalls under exploration noise ({n} robots, commands from the '
          f'training ranges): {fell.mean():.1%} fell')
    print('| v_x command bin (m/s) | robots | fell |')
    print('|---|---|---|')
    edges = np.linspace(cmd[:, 0].min(), cmd[:, 0].max() + 1e-9, 7)
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (cmd[:, 0] >= lo) & (cmd[:, 0] < hi)
        print(f'| [{lo:+.2f}, {hi:+.2f}) | {int(m.sum())} | {int(fell[m].sum())} |')
    if (~fell).any():
        walk = tilt[:, ~fell]
        print(f'tilt of the robots that did not fall: median {np.median(walk):.1f}°, 99th '
              f'percentile {np.percentile(walk, 99):.1f}°, {np.mean(walk > LEAN_DEG):.2%} of '
              f'their steps above {LEAN_DEG:.0f}°')
    for c, k, roll, pitch, z, lead in events:
        print(f'  fell: command v_x {c[0]:+.2f} ω_z {c[2]:+.2f}, step {k}, roll {roll:+.0f}°, '
              f'pitch {pitch:+.0f}°, base height {z:.2f} m, tilt above {LEAN_DEG:.0f}° for the '
              f'last {lead} steps')


#: a lean (deg) that the falls table reports the lead time of
LEAN_DEG = 8.0


def _lean_lead(tilt: np.ndarray, lean: float) -> int:
    """Steps at the end of a (T,) tilt series (deg) since it last rose above `lean`."""
    below = np.flatnonzero(tilt <= lean)
    return int(tilt.size - 1 - below[-1]) if below.size else int(tilt.size)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('policy', help='a policy file (policies/*.safetensors or a run\'s candidate)')
    p.add_argument('--commands', default='-1,-0.5,0,0.5,1,1.5,2',
                   help='fixed v_x commands of the speed table, m/s (comma separated)')
    p.add_argument('--num-robots', type=int, default=4, help='robots per fixed command')
    p.add_argument('--fleet', type=int, default=64, help='robots of the falls table')
    p.add_argument('--steps', type=int, default=500, help='control steps per episode')
    p.add_argument('--seed', type=int, default=7)
    p.add_argument('--task', dest='task_set', action='append', default=[], metavar='KEY=VALUE',
                   help='override a task setting of the policy (YAML value); repeatable')
    p.add_argument('--log-std', type=float, default=None,
                   help='exploration log σ of the falls table (default: the policy\'s own)')
    args = p.parse_args(argv)
    if args.num_robots < 1 or args.fleet < 1 or args.steps < 10:
        p.error('--num-robots and --fleet must be >= 1 and --steps >= 10')
    try:
        commands = [float(c) for c in args.commands.split(',')]
    except ValueError:
        p.error(f'--commands: expected comma-separated numbers, got {args.commands!r}')
    task_set = parse_assignments(args.task_set, '--task')
    policy = Policy.from_file(args.policy)
    if args.log_std is not None:            # σ = e^X everywhere: clamp the log σ head to X
        policy.actor.log_std_min = policy.actor.log_std_max = float(args.log_std)
    print(f'{args.policy}: robot {policy.info["robot"]}'
          + (f', task overrides {task_set}' if task_set else '')
          + (f', exploration σ = e^{args.log_std}' if args.log_std is not None else ''))
    speeds(policy, commands, args.num_robots, args.steps, args.seed, task_set)
    falls(policy, args.fleet, args.steps, args.seed, task_set)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
