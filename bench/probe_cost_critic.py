"""Critic calibration probe: do a run's critics know what the current policy will cost?

Not a speed benchmark. SDAC's constraint estimate F_k is built from the cost critics' atoms
Z_Ck(s, a), so a critic that underrates the fall hazard lets the policy spend more of the
budget than the limit allows. This probe measures it on a training checkpoint:

1. A fleet of --num-robots robots runs the checkpoint's policy for --steps control steps as
   the training fleet does (stochastic actions, the run's robot and task settings).
2. For every state s_t with t < --horizon (so the discounted tail beyond the episode is small)
   the realized discounted cost-to-go G_k(t) = Σ_{j≥t} γ^(j−t) c_k(j) is computed from the
   rollout; a robot fallen at the episode's end adds its frozen tail γ^(T−t)·c_k(T−1)/(1−γ)
   (a fallen robot repeats its cost, the critics bootstrap it so).
3. The critics' mean Q_Ck(s_t, a_t) = mean over critics and atoms of Z_Ck is compared with
   G_k(t): the mean over the live (not yet fallen) states — an unbiased Monte Carlo check of
   the critics' mean — and, for the first cost, per bin of the critic's own value (binning by
   the critic, not by the outcome, keeps the comparison fair). A calibrated critic has
   critic ≈ realized in every row.

Usage: python bench/probe_cost_critic.py RUN_DIR_OR_CHECKPOINT [--num-robots 128]
       [--steps 500] [--horizon 150] [--seed 21]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from sdac_ros.agent import SDAC, checkpoint
from sdac_ros.task import LocomotionEnv, TaskConfig
from sdac_ros.training.trainer import CHECKPOINT

BINS = (-np.inf, 0.5, 2.0, 10.0, np.inf)   # of the critic's mean Q_C1, discounted units


def rollout(agent: SDAC, robot: str, task: dict, n: int, steps: int, seed: int):
    """(obs, actions, costs, fallen) of a stochastic fleet rollout, each (T, N, ...)."""
    env = LocomotionEnv(robot, num_envs=n, config=TaskConfig(**{**task, 'episode_length': steps}),
                        seed=seed)
    try:
        obs = env.reset(seed=seed)
        out: dict[str, list] = {'obs': [], 'act': [], 'cost': [], 'fallen': []}
        for _ in range(steps):
            act, _ = agent.act(obs)
            res = env.step(act)
            for key, value in (('obs', obs), ('act', act), ('cost', res.costs),
                               ('fallen', res.info['fallen'].copy())):
                out[key].append(value)
            obs = res.obs
        return env.cost_names, *(np.asarray(out[k]) for k in ('obs', 'act', 'cost', 'fallen'))
    finally:
        env.close()


def cost_to_go(cost: np.ndarray, fallen_at_end: np.ndarray, gamma: float) -> np.ndarray:
    """G(t) = c(t) + γ G(t+1), with the frozen tail c(T−1)/(1−γ) for the fallen robots."""
    acc = np.where(fallen_at_end[:, None], cost[-1] / (1.0 - gamma), 0.0)
    out = np.zeros_like(cost, dtype=np.float64)
    for t in range(cost.shape[0] - 1, -1, -1):
        acc = cost[t] + gamma * acc
        out[t] = acc
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('checkpoint', type=Path)
    p.add_argument('--num-robots', type=int, default=128)
    p.add_argument('--steps', type=int, default=500)
    p.add_argument('--horizon', type=int, default=150)
    p.add_argument('--seed', type=int, default=21)
    args = p.parse_args(argv)
    if not 0 < args.horizon < args.steps:
        p.error('--horizon must be in (0, --steps)')
    path = args.checkpoint / CHECKPOINT if args.checkpoint.is_dir() else args.checkpoint
    agent = SDAC.load(path)
    _, meta = checkpoint.load_file(path)
    train = json.loads(meta['trainer'])['train_config']
    names, obs, act, cost, fallen = rollout(agent, train['robot'], dict(train.get('task', {})),
                                            args.num_robots, args.steps, args.seed)
    gamma, h = agent.cfg.gamma, args.horizon
    g = cost_to_go(cost, fallen[-1], gamma)[:h]                    # (H, N, K)
    live = ~fallen[:h]                                             # not fallen before acting
    with torch.no_grad():
        o = agent.normalizer.normalize(torch.as_tensor(obs[:h].reshape(-1, obs.shape[-1]),
                                                       dtype=torch.float32, device=agent.device))
        a = torch.as_tensor(act[:h].reshape(-1, act.shape[-1]), dtype=torch.float32,
                            device=agent.device)
        q = agent.critics(o, a).mean(dim=(1, 3))[1:].t().cpu().numpy()   # (H·N, K)
    q = q.reshape(h, args.num_robots, -1)
    print(f'{path}: {train["robot"]}, {agent.total_steps:,d} steps; fleet of '
          f'{args.num_robots}: {fallen[-1].mean():.0%} fell within {args.steps} steps; '
          f'{int(live.sum())} live states with t < {h}')
    print('| cost | critic mean Q_C | realized G | realized / critic |')
    print('|---|---|---|---|')
    for k, name in enumerate(names):
        qk, gk = q[..., k][live].mean(), g[..., k][live].mean()
        ratio = f'{gk / qk:.2f}' if qk > 1e-6 else '—'
        print(f'| {name} | {qk:.2f} | {gk:.2f} | {ratio} |')
    print(f'\n{names[0]}, by the critic\'s value:')
    print('| critic mean in | states | critic mean | realized G |')
    print('|---|---|---|---|')
    q0, g0 = q[..., 0][live], g[..., 0][live]
    for lo, hi in zip(BINS[:-1], BINS[1:]):
        m = (q0 > lo) & (q0 <= hi)
        if m.any():
            print(f'| ({lo:g}, {hi:g}] | {int(m.sum())} | {q0[m].mean():.2f} | {g0[m].mean():.2f} |')


if __name__ == '__main__':
    main()
