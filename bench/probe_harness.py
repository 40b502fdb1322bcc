"""Does the training harness hold a fleet up, or blow it up? Falls and torques per torque cap.

A probe for `task.assist_gains` (and the wall, `assist_deadband_deg`): for each cap
τ_max ∈ --caps (`task.assist_torque_max`, 0 = none) a fleet of --robots robots runs --steps
control steps under a policy's own exploration noise, with the run's task (harness included)
and commands from its training ranges. The table shows, per cap:
- falls: robots that fell (a fallen robot is frozen until its episode ends);
- blow-ups: falls whose fall-step reward is below --blow-up (default −5; a walking Cassie's
  per-step reward is about −0.1). The harness is an explicit feedback held over a 20 ms
  control step, so on a collapsing robot its damping can overshoot and diverge, and the
  fallen robot then repeats that step's reward to the end of its episode;
- the tilt cost per step (the training cost, the wall's included);
- the harness torque |τ| over the standing robots' steps: median, 99th and 99.9th
  percentiles, maximum, and the share of steps above 300 N m.

Session 26 (docs/sessions/2026-12-16-session26.md): on cs_wd4's 384 k policy, every fall
under the uncapped wall was a blow-up; a 600 N m cap removed them without weakening the wall.

Usage: python bench/probe_harness.py POLICY RUN_CONFIG [--caps 0,300,600,1000] [--robots 32]
       [--steps 1500] [--seed 1] [--blow-up -5]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a source checkout

from sdac_ros.agent import Policy  # noqa: E402
from sdac_ros.task import LocomotionEnv, TaskConfig  # noqa: E402


def harness_rollout(policy: Policy, robot: str, task: dict, cap: float, robots: int,
                    steps: int, seed: int, blow_up: float = -5.0) -> dict[str, float]:
    """One fleet under `policy`'s own noise with the harness capped at `cap` N m: falls,
    blow-ups (falls whose step reward < blow_up), tilt cost per step, |τ| statistics."""
    cfg = TaskConfig(**{**task, 'assist_torque_max': cap})
    if not any(g > 0.0 for g in cfg.assist_gains):
        raise ValueError('the run has no harness: set task.assist_gains')
    env = LocomotionEnv(robot, num_envs=robots, config=cfg, seed=seed)
    try:
        obs = env.reset(seed=seed)
        falls = blow_ups = 0
        tilt = 0.0
        torques = []
        for _ in range(steps):
            was = env.fleet.fallen.copy()
            tau = env._assist_torque()
            if tau is not None:
                torques.append(np.linalg.norm(tau, axis=1)[~was])
            res = env.step(policy.act(obs, deterministic=False))
            newly = res.info['fallen'] & ~was
            falls += int(newly.sum())
            blow_ups += int((newly & (res.reward < blow_up)).sum())
            tilt += float(res.costs[:, 0].sum())
            obs = res.obs
    finally:
        env.close()
    t = np.concatenate(torques) if torques else np.zeros(1)
    return {'falls': falls, 'blow_ups': blow_ups, 'tilt': tilt / (robots * steps),
            'p50': float(np.percentile(t, 50)), 'p99': float(np.percentile(t, 99)),
            'p999': float(np.percentile(t, 99.9)), 'max': float(t.max()),
            'above300': float(np.mean(t > 300.0))}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('policy')
    p.add_argument('config', help='the run YAML whose task (harness included) is probed')
    p.add_argument('--caps', default='0,300,600,1000')
    p.add_argument('--robots', type=int, default=32)
    p.add_argument('--steps', type=int, default=1500)
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--blow-up', type=float, default=-5.0)
    args = p.parse_args(argv)
    from sdac_ros.training import TrainConfig
    run = TrainConfig.from_yaml(args.config)
    task = dict(run.task)
    policy = Policy.from_file(args.policy)
    caps = [float(c) for c in args.caps.split(',')]
    print(f'{args.policy}: {run.robot}, {args.robots} robots x {args.steps} steps under the '
          f'policy\'s own noise, seed {args.seed}, harness {task.get("assist_gains")} '
          f'past {task.get("assist_deadband_deg", 0.0)} deg')
    print('| cap τ_max (N m) | falls | blow-ups | tilt cost/step | |τ| median | p99 | p99.9 '
          '| max | share > 300 N m |')
    print('|---|---|---|---|---|---|---|---|---|')
    for cap in caps:
        r = harness_rollout(policy, run.robot, task, cap, args.robots, args.steps, args.seed,
                            args.blow_up)
        print(f'| {cap:.0f} | {r["falls"]} | {r["blow_ups"]} | {r["tilt"]:.4f} | '
              f'{r["p50"]:.0f} | {r["p99"]:.0f} | {r["p999"]:.0f} | {r["max"]:.0f} | '
              f'{r["above300"]:.4f} |', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
