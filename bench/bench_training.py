"""Training throughput, fast preset vs paper preset vs the default schedule, in one run.

Prints, for the fast and paper presets and the default schedule (fast + the `sdac:`
overrides of config/train.yaml): environment steps per second collected by the fleet with
the actor in the loop, seconds per SDAC update (one update on a replay filled from the
fleet), and their ratios; then the wall time to the first evaluation that meets every cost
limit, by training the fast preset until it does (`--train-minutes` caps it). With
`--from-run DIR` (repeatable) it measures and trains nothing and prints, for those existing
runs, the training time to each tracking level.

    python bench/bench_training.py [--robot mini_cheetah] [--train-minutes 60]
                                   [--from-run DIR ...] [--skip-paper]
"""
from __future__ import annotations

import argparse
import csv
import shutil
import time
from pathlib import Path

import numpy as np
import torch

from sdac_ros.agent import SDAC, SDACConfig
from sdac_ros.task import LocomotionEnv, TaskConfig
from sdac_ros.training import TrainConfig, Trainer

FAST_TASK = {'use_trajectory_generator': True, 'foot_lift_height': 0.05}


def collect_and_update(robot: str, preset: str, num_envs: int, threads: int,
                       task: dict, sdac_over: dict) -> tuple[float, float, dict]:
    torch.set_num_threads(threads)
    cfg = SDACConfig.preset(preset, **sdac_over)
    env = LocomotionEnv(robot=robot, num_envs=num_envs, config=TaskConfig(**task),
                        num_threads=threads, seed=0)
    agent = SDAC(env.obs_dim, env.act_dim, env.num_costs, cfg, num_streams=num_envs)
    obs = env.reset(seed=0)
    ids = np.arange(num_envs)
    steps_needed = cfg.batch_size + cfg.segment_length * num_envs
    t0 = time.perf_counter()
    n = 0
    while n < steps_needed:
        a, logp = agent.act(obs)
        res = env.step(a)
        agent.observe(ids, obs, a, logp, res.reward, res.costs, res.terminated, res.truncated,
                      res.final_obs)
        obs = res.obs
        n += num_envs
    collect_rate = n / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    stats = agent.update()
    update_s = time.perf_counter() - t0
    env.close()
    return collect_rate, update_s, stats


def first_feasible_from_csv(path: Path, rms_vx: float = float('inf')
                            ) -> tuple[float, int] | None:
    """(training seconds, env steps) of the first evaluation that met every limit with no
    fall and RMS v_x <= rms_vx; None if there is none."""
    with open(path, newline='') as f:
        for row in csv.DictReader(f):
            if (row.get('limits_met') in ('True', 'true', '1')
                    and float(row.get('fall_rate') or 0) == 0.0
                    and float(row['rms_vx']) <= rms_vx):
                return float(row['time']), int(float(row['steps']))
    return None


def default_sdac_overrides() -> dict:
    """The `sdac:` overrides of config/train.yaml (what `sdac-train` uses by default)."""
    from sim_bridge.paths import config_dir
    return dict(TrainConfig.from_yaml(config_dir() / 'train.yaml').sdac)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--robot', default='mini_cheetah')
    p.add_argument('--num-envs', type=int, default=16)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--train-minutes', type=float, default=60.0)
    p.add_argument('--from-run', action='append', default=[],
                   help="read this run's eval.csv instead of measuring and training "
                        '(repeatable: runs are compared by the training time to each '
                        'tracking level)')
    p.add_argument('--skip-paper', action='store_true')
    args = p.parse_args()
    if args.from_run:
        levels = [float('inf'), 0.8, 0.6, 0.5, 0.4, 0.3, 0.25]
        print('training time to the first evaluation within every limit, no fall, and '
              'RMS v_x <= level:')
        print('run'.ljust(28) + ''.join(('any' if lv == float('inf') else f'{lv:.2f}').rjust(10)
                                        for lv in levels))
        for run_dir in args.from_run:
            cells = []
            for lv in levels:
                found = first_feasible_from_csv(Path(run_dir) / 'eval.csv', lv)
                cells.append(f'{found[0] / 60:.0f} min' if found else '—')
            print(str(run_dir).ljust(28) + ''.join(c.rjust(10) for c in cells))
        return
    fast_sdac = {'update_every': 2000, 'latest_steps': 2000, 'init_log_std': -3.0}
    rows = []
    default_sdac = {**fast_sdac, **default_sdac_overrides()}
    for name, preset, task, over in [('fast', 'fast', FAST_TASK, fast_sdac),
                                     ('paper', 'paper', {}, {}),
                                     ('default', 'fast', FAST_TASK, default_sdac)]:
        if preset == 'paper' and args.skip_paper:
            continue
        rate, upd, stats = collect_and_update(args.robot, preset, args.num_envs, args.threads,
                                              task, over)
        every = SDACConfig.preset(preset, **over).update_every
        # wall seconds per environment step of training: collection + amortised update
        per_step = 1.0 / rate + upd / every
        rows.append((name, rate, upd, every, 1.0 / per_step))
        print(f'{name:7s}: collect {rate:8.0f} env steps/s | update {upd:7.2f} s '
              f'(critic {stats.get("time/critic", 0):.2f} s, td targets '
              f'{stats.get("time/td_targets", 0):.3f} s, policy {stats.get("time/policy", 0):.2f} s)'
              f' every {every} steps | training {1.0 / per_step:7.0f} env steps/s', flush=True)
    by = {r[0]: r for r in rows}
    if 'paper' in by:
        print(f'fast / paper: training throughput ratio {by["fast"][4] / by["paper"][4]:.1f}x, '
              f'update time ratio {by["paper"][2] / by["fast"][2]:.1f}x')
    f, d = by['fast'], by['default']
    print(f'default / fast: policy updates per second of training '
          f'{(d[4] / d[3]) / (f[4] / f[3]):.2f}x, env steps per second {d[4] / f[4]:.2f}x')
    run = Path('runs/bench_training')
    cfg = TrainConfig(robot=args.robot, preset='fast', sdac=fast_sdac, task=FAST_TASK,
                      num_envs=args.num_envs, num_threads=args.threads,
                      total_steps=10 ** 9, run_dir=str(run), resume=False, eval_every=20_000,
                      checkpoint_every=10 ** 6)
    if (run / 'progress.csv').exists():       # a previous benchmark's run: start afresh
        shutil.rmtree(run)
    trainer = Trainer(cfg)
    t0 = time.perf_counter()
    for row in trainer.iterate():
        ev = row.get('eval')
        if ev and ev['limits_met']:
            print(f'first evaluation meeting every limit: {trainer.elapsed / 60:.1f} min of '
                  f'training at {trainer.steps:,d} env steps (target < 60 min); eval costs '
                  f'{[round(c, 3) for c in ev["cost_rates"]]}, rms_vx {ev["rms_vx"]:.3f}')
            break
        if time.perf_counter() - t0 > args.train_minutes * 60:
            print(f'no evaluation met every limit within {args.train_minutes} min '
                  f'({trainer.steps:,d} steps)')
            break
    trainer.close()


if __name__ == '__main__':
    main()
