"""Spread of the constraint estimate F_k(ψ_old) across batch draws, in one run.

Loads an agent checkpoint (a training run's `checkpoint.safetensors`: replay, critics, actor)
and draws the policy step's states many times, two ways:

* segments — the update's batch: the latest steps + random contiguous replay segments
  (`policy_states: 0`, the public code);
* independent — `policy_states` states drawn independently and uniformly from the replay.

For each draw it computes the surrogate values F_k at the current actor exactly as the update
does (SDAC.policy_surrogates), and prints mean, std, min and max of F_k per cost against d_k,
the std ratio segments / independent, and the share of draws on each side of d_k (the draw
decides the step kind when the two sides are both frequent).

    python bench/bench_constraint_estimate.py runs/<run>/checkpoint.safetensors
                                              [--draws 20] [--states 4000]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

from sdac_ros.agent import SDAC


def segment_states(agent: SDAC):
    cfg = agent.cfg
    length = cfg.segment_length
    batch = agent.replay.sample_segments(cfg.batch_size // length, length,
                                         cfg.latest_steps // length, generator=agent._gen)
    n = batch.reward.numel()
    return (agent.normalizer.normalize(batch.obs.reshape(n, -1)), batch.action.reshape(n, -1),
            batch.mu_logp.reshape(n))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('checkpoint', help='an SDAC agent checkpoint with its replay')
    p.add_argument('--draws', type=int, default=20)
    p.add_argument('--states', type=int, default=None,
                   help='independent states per draw (default: the batch size)')
    args = p.parse_args(argv)
    path = Path(args.checkpoint)
    if not path.is_file():
        print(f'bench_constraint_estimate: no checkpoint at {path}', file=sys.stderr)
        return 2
    if args.draws < 2:
        print('bench_constraint_estimate: --draws must be >= 2', file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    agent = SDAC.load(str(path), device='cpu')
    cfg = agent.cfg
    n_ind = args.states or cfg.batch_size
    d = np.asarray(cfg.d)
    tilt = agent.replay.data['costs'][..., 0][torch.arange(agent.replay.stream_capacity)[None, :]
                                              < agent.replay.size[:, None]]
    print(f'{path}: {int(agent.replay.size.sum()):,} replay steps, cost-0 ≥ 0.5 in '
          f'{float((tilt >= 0.5).float().mean()):.2%} of them; α = {cfg.risk_level}, '
          f'd = {np.round(d, 3).tolist()}')
    for p_ in agent.critics.parameters():
        p_.requires_grad_(False)
    results = {}
    for name, draw in (('segments', lambda: segment_states(agent)),
                       ('independent', lambda: agent.sample_policy_states(n_ind)[:3])):
        values, t0 = [], time.perf_counter()
        for _ in range(args.draws):
            obs_n, action, mu_logp = draw()
            noise = torch.randn(obs_n.shape[0], agent.act_dim, generator=agent._gen)
            values.append(agent.policy_surrogates(obs_n, action, mu_logp, noise).F0)
        f = np.asarray(values)
        results[name] = f
        n_states = obs_n.shape[0]
        print(f'{name:12s} ({n_states} states, {(time.perf_counter() - t0) / args.draws:.2f} s '
              f'per draw)')
        for k in range(f.shape[1]):
            above = float((f[:, k] > d[k]).mean())
            print(f'   F_{k}: mean {f[:, k].mean():8.3f}  std {f[:, k].std():7.3f}  '
                  f'min {f[:, k].min():8.3f}  max {f[:, k].max():8.3f}  '
                  f'> d in {above:4.0%} of draws')
    ratio = results['segments'].std(0) / np.maximum(results['independent'].std(0), 1e-12)
    print('std ratio segments / independent: ' + ', '.join(f'F_{k} {r:.1f}x'
                                                           for k, r in enumerate(ratio)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
