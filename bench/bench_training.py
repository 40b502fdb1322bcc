"""Training throughput, fast preset vs paper preset, measured in one run.

Prints, for each preset: environment steps per second collected by the fleet with the
preset's actor in the loop, seconds per SDAC update (one update on a replay filled from
the fleet), and their ratio; then the wall time to the first evaluation that meets every
cost limit — by training the fast preset until it does (`--train-minutes` caps it), or read
from an existing run's eval.csv (`--from-run runs/x`).

    python bench/bench_training.py [--robot mini_cheetah] [--train-minutes 60] [--from-run DIR]
"""
from __future__ import annotations

import argparse
import csv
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


def first_feasible_from_csv(path: Path) -> tuple[float, int] | None:
    with open(path, newline='') as f:
        for row in csv.DictReader(f):
            if row.get('limits_met') in ('True', 'true', '1'):
                return float(row['time']), int(float(row['steps']))
    return None


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--robot', default='mini_cheetah')
    p.add_argument('--num-envs', type=int, default=16)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--train-minutes', type=float, default=60.0)
    p.add_argument('--from-run', default=None, help='read eval.csv of this run instead')
    p.add_argument('--skip-paper', action='store_true')
    args = p.parse_args()
    fast_sdac = {'update_every': 2000, 'latest_steps': 2000, 'init_log_std': -3.0}
    rows = []
    for preset, task, over in [('fast', FAST_TASK, fast_sdac), ('paper', {}, {})]:
        if preset == 'paper' and args.skip_paper:
            continue
        rate, upd, stats = collect_and_update(args.robot, preset, args.num_envs, args.threads,
                                              task, over)
        every = SDACConfig.preset(preset, **over).update_every
        # wall seconds per environment step of training: collection + amortised update
        per_step = 1.0 / rate + upd / every
        rows.append((preset, rate, upd, every, 1.0 / per_step))
        print(f'{preset:5s}: collect {rate:8.0f} env steps/s | update {upd:7.2f} s '
              f'(critic {stats.get("time/critic", 0):.2f} s, td targets '
              f'{stats.get("time/td_targets", 0):.3f} s, policy {stats.get("time/policy", 0):.2f} s)'
              f' every {every} steps | training {1.0 / per_step:7.0f} env steps/s', flush=True)
    if len(rows) == 2:
        print(f'fast / paper: training throughput ratio {rows[0][4] / rows[1][4]:.1f}x, '
              f'update time ratio {rows[1][2] / rows[0][2]:.1f}x')
    if args.from_run:
        found = first_feasible_from_csv(Path(args.from_run) / 'eval.csv')
        print('first evaluation meeting every limit (from run):',
              f'{found[0] / 60:.1f} min at {found[1]:,d} steps' if found else 'none yet')
        return
    run = Path('runs/bench_training')
    cfg = TrainConfig(robot=args.robot, preset='fast', sdac=fast_sdac, task=FAST_TASK,
                      num_envs=args.num_envs, num_threads=args.threads,
                      total_steps=10 ** 9, run_dir=str(run), resume=False, eval_every=20_000,
                      checkpoint_every=10 ** 6)
    if (run / 'progress.csv').exists():
        for f in run.iterdir():
            f.unlink()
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
