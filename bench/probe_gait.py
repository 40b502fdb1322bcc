"""Open-loop robustness probe: can this robot trot on its reference pose before any learning?

Not a speed benchmark: a check to run on a new robot (or new gains) before training it.
For each setting, N robots run 10 s (500 control steps) on a zero command with a fixed
action pattern, and the table shows the per-step cost rates (tilt, CoM height, contact
timing) and the fraction of robots that fell:

  stand            a = 0, no trajectory generator (the paper's q_ref)
  lift h           a = 0, reference foot lift of h m in phase with the gait clock
  noise σ          a = tanh(σ·ε), ε ~ N(0, I) i.i.d. per step and joint (no lift): how much
                   exploration noise the robot survives at the standing pose
  lift h, noise σ  both
  offset j ±δ      a = ±δ on joint j of every leg (constant), no lift

A robot that falls here under small noise or a small lift makes SDAC's first updates
recovery steps; the policy must then learn to balance before it can learn to walk.
The session-4 record (`docs/sessions/2026-12-14-session4.md`) has what it showed for
Laikago at kp 100 vs 200.

Usage: python bench/probe_gait.py [robot-or-yaml ...] [--num-robots 8] [--steps 500]
"""
from __future__ import annotations

import argparse

import numpy as np

from sdac_ros.task.config import TaskConfig
from sdac_ros.task.env import LocomotionEnv
from sim_bridge.robot import load_robot

LIFTS = (0.02, 0.03, 0.05)
SIGMAS = (0.01, 0.03, 0.05, 0.1)
OFFSET = 0.02


def probe(robot: str, lift: float = 0.0, sigma: float = 0.0, offset=None,
          n: int = 8, steps: int = 500, seed: int = 0) -> tuple[np.ndarray, float]:
    """(cost rates (3,), fall fraction) of n robots over `steps` control steps."""
    cfg = TaskConfig(use_trajectory_generator=lift > 0.0, foot_lift_height=lift,
                     resample_commands=False, fixed_command=(0.0, 0.0, 0.0))
    env = LocomotionEnv(robot, num_envs=n, config=cfg, seed=seed)
    rng = np.random.default_rng(seed)
    base = np.zeros((n, env.act_dim)) if offset is None else np.broadcast_to(offset, (n, env.act_dim))
    cost_sum, fell = np.zeros(env.num_costs), np.zeros(n, dtype=bool)
    try:
        for _ in range(steps):
            a = base if sigma == 0.0 else np.tanh(np.arctanh(np.clip(base, -0.999, 0.999))
                                                  + sigma * rng.standard_normal(base.shape))
            r = env.step(a)
            cost_sum += r.costs.mean(axis=0)
            fell |= r.info['fallen']
    finally:
        env.close()
    return cost_sum / steps, float(fell.mean())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('robots', nargs='*', default=['mini_cheetah', 'laikago', 'cassie'],
                   help='robot names or robot YAML paths')
    p.add_argument('--num-robots', dest='n', type=int, default=8)
    p.add_argument('--steps', type=int, default=500)
    args = p.parse_args()
    for robot in args.robots:
        spec = load_robot(robot)
        n_joints, per_leg = spec.n_joints, spec.n_joints // spec.n_legs
        rows = [('stand', {})]
        rows += [(f'lift {h:.2f} m', {'lift': h}) for h in LIFTS]
        rows += [(f'noise σ {s:.2f}', {'sigma': s}) for s in SIGMAS]
        rows += [(f'lift {LIFTS[-1]:.2f} m, noise σ {s:.2f}', {'lift': LIFTS[-1], 'sigma': s})
                 for s in SIGMAS[:2]]
        for j in range(per_leg):
            for sign in (1.0, -1.0):
                off = np.zeros(n_joints)
                off[j::per_leg] = sign * OFFSET
                rows.append((f'offset joint {j} {sign * OFFSET:+.2f}', {'offset': off}))
        print(f'\n{robot}: {args.n} robots × {args.steps} steps, zero command')
        print('| setting | tilt | com_height | contact_timing | fell |\n|---|---|---|---|---|')
        for name, kw in rows:
            c, f = probe(robot, n=args.n, steps=args.steps, **kw)
            print(f'| {name} | {c[0]:.3f} | {c[1]:.3f} | {c[2]:.3f} | {f:.2f} |', flush=True)


if __name__ == '__main__':
    main()
