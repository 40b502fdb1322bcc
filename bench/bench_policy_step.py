"""Micro-benchmark of the SDAC policy-step direction at the paper's settings.

Times the full `policy_direction` (one batched CG over the K + 1 = 4 right-hand sides with the
Gauss–Newton Fisher-vector product on a subsample of the states) against the plain approach of
the public code: double backward through the KL on the whole batch, 4 separate CG solves of 10
iterations = 40 Fisher-vector products. The plain time is extrapolated from a few products
(--plain-fvps) unless --full-plain is given; the output says which.

Settings: 10,000 states, obs 119, act 12, 2×512 actor, CG 10 iterations, K = 3, damping 0.01,
ε = 0.001. Run: python bench/bench_policy_step.py [--fisher-frac 0.1] [--full-plain]
[--threads N]. Both methods run in the same process, so the ratio is measured in one run; on a
shared, oversubscribed machine absolute times (and the ratio) vary a lot, see the load line.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Callable, Tuple

import numpy as np
import torch
from torch import nn
from torch.nn.utils import parameters_to_vector

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from sdac_ros.agent.trust_region import (  # noqa: E402
    conjugate_gradient,
    fisher_vector_product,
    policy_direction,
)

__all__ = ['main']


class InlineActor(nn.Module):
    """2×512 ReLU MLP → (mean, log σ), used when sdac_ros.agent.networks is unavailable."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: int = 512) -> None:
        super().__init__()
        self.act_dim = act_dim
        self.trunk = nn.Sequential(nn.Linear(obs_dim, hidden), nn.ReLU(),
                                   nn.Linear(hidden, hidden), nn.ReLU())
        self.head = nn.Linear(hidden, 2 * act_dim)

    def dist_params(self, obs: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.head(self.trunk(obs)).split(self.act_dim, dim=-1)
        return mean, log_std.clamp(-20.0, 2.0)


def make_actor(obs_dim: int, act_dim: int) -> Tuple[nn.Module, str]:
    try:
        from sdac_ros.agent.networks import Actor
        return Actor(obs_dim, act_dim, hidden=(512, 512)), 'sdac_ros.agent.networks.Actor'
    except Exception:  # networks.py missing or API changed: fall back to the inline MLP
        return InlineActor(obs_dim, act_dim), 'inline MLP actor'


def plain_fvp(actor: nn.Module, obs: torch.Tensor, damping: float) -> Callable:
    """Public-code FVP: H v = ∇(∇KL · v) by double backward through the KL on all states."""
    params = list(actor.parameters())
    mean, log_std = actor.dist_params(obs)
    m0, l0 = mean.detach(), log_std.detach()
    kl = (log_std - l0 + (torch.exp(2 * l0) + (m0 - mean) ** 2)
          / (2 * torch.exp(2 * log_std)) - 0.5).sum(-1).mean()       # KL(π_old‖π), at π_old
    grad_kl = parameters_to_vector(torch.autograd.grad(kl, params, create_graph=True))

    def hvp(v: torch.Tensor) -> torch.Tensor:
        col = v.reshape(-1)                                      # one column: (P,) or (P, 1)
        hv = torch.autograd.grad(grad_kl @ col, params, retain_graph=True)
        return (parameters_to_vector(hv) + damping * col).reshape(v.shape)
    return hvp


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--states', type=int, default=10_000)
    ap.add_argument('--obs', type=int, default=119)
    ap.add_argument('--act', type=int, default=12)
    ap.add_argument('--fisher-frac', type=float, default=0.1)
    ap.add_argument('--cg-iters', type=int, default=10)
    ap.add_argument('--plain-fvps', type=int, default=3,
                    help='plain FVPs actually timed (extrapolated to 4·cg_iters)')
    ap.add_argument('--full-plain', action='store_true', help='run all 40 plain FVPs')
    ap.add_argument('--repeats', type=int, default=2, help='fast runs; the best is reported')
    ap.add_argument('--threads', type=int, default=0,
                    help='torch intra-op threads (0: torch default); 1 resists oversubscription')
    args = ap.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)

    torch.manual_seed(0)
    K, eps, damping, zeta = 3, 1e-3, 0.01, 0.025
    actor, actor_name = make_actor(args.obs, args.act)
    obs = torch.randn(args.states, args.obs)
    params = list(actor.parameters())
    P = sum(p.numel() for p in params)
    load = os.getloadavg()[0] if hasattr(os, 'getloadavg') else float('nan')
    print(f'machine: {os.cpu_count()} CPUs, 1-min load average {load:.2f} at start')
    print(f'policy-step benchmark: {args.states} states, obs {args.obs}, act {args.act}, '
          f'{actor_name}, P = {P} parameters, K = {K}, CG {args.cg_iters} iterations, '
          f'torch threads {torch.get_num_threads()}')

    # Surrogate gradients (not timed: both methods need them): J and F_k linear in (μ, log σ).
    mean, log_std = actor.dist_params(obs)
    w = torch.randn(K + 1, 2 * args.act)
    out = torch.cat([mean, log_std], 1)
    grads = [parameters_to_vector(torch.autograd.grad((out @ w[i]).mean(), params,
                                                      retain_graph=True)) for i in range(K + 1)]
    g, B = grads[0], torch.stack(grads[1:], 1)
    d = np.zeros(K)
    F = np.array([1e-4, -1.0, -1.0])                # one constraint just violated

    # --- fast: Gauss–Newton FVP on a subsample + one batched CG inside policy_direction ---
    fast_times = []
    for rep in range(args.repeats):
        t0 = time.perf_counter()
        hvp = fisher_vector_product(actor, obs, damping, subsample=args.fisher_frac,
                                    generator=torch.Generator().manual_seed(rep))
        step = policy_direction(g, B, F, d, hvp, eps, zeta, cg_iters=args.cg_iters)
        fast_times.append(time.perf_counter() - t0)
    t_fast = min(fast_times)
    print(f'fast : policy_direction, Gauss-Newton FVP on {hvp.indices.numel()} states '
          f'({args.fisher_frac:.0%}), one batched CG over {K + 1} columns: '
          f'{t_fast:.3f} s (best of {args.repeats}: '
          + ', '.join(f'{t:.3f}' for t in fast_times) + f') -> kind {step.kind}')

    # --- plain: double-backward FVP on all states, 4 separate CG solves ---
    n_total = (K + 1) * args.cg_iters
    t0 = time.perf_counter()
    hvp_plain = plain_fvp(actor, obs, damping)
    t_setup = time.perf_counter() - t0
    if args.full_plain:
        t0 = time.perf_counter()
        for j in range(K + 1):
            conjugate_gradient(hvp_plain, torch.cat([g[:, None], B], 1)[:, j],
                               iters=args.cg_iters, tol=0.0)
        t_cg = time.perf_counter() - t0
        t_one = t_cg / n_total
        t_plain = t_setup + t_cg
        how = f'measured, {n_total} FVPs'
    else:
        v = torch.randn(P)
        t_each = []
        for _ in range(args.plain_fvps):
            t0 = time.perf_counter()
            hvp_plain(v)
            t_each.append(time.perf_counter() - t0)
        t_one = min(t_each)                       # best FVP, like the best fast run
        t_plain = t_setup + n_total * t_one
        how = (f'extrapolated: setup {t_setup:.3f} s + {n_total} x {t_one:.3f} s per FVP '
               f'(best of {args.plain_fvps} timed FVPs: '
               + ', '.join(f'{t:.3f}' for t in t_each) + ')')
    print(f'plain: double-backward FVP on all {args.states} states, {K + 1} separate CG '
          f'solves x {args.cg_iters} iterations: {t_plain:.3f} s ({how})')
    print(f'ratio plain / fast = {t_plain / t_fast:.1f}x '
          f'(fast target < 2 s: {"met" if t_fast < 2.0 else "NOT met"})')

    # --- per-product breakdown and a correctness check on the same states ---
    V = torch.randn(P, K + 1)
    hvp_full = fisher_vector_product(actor, obs, damping)          # all states, no subsample
    t0 = time.perf_counter()
    hv_fast = hvp_full(V)
    t_gn_full = time.perf_counter() - t0
    t0 = time.perf_counter()
    hvp(V)
    t_gn_sub = time.perf_counter() - t0
    hv_plain = hvp_plain(V[:, 0])
    rel = float((hv_fast[:, 0] - hv_plain).norm() / hv_plain.norm())
    print(f'one product with {K + 1} columns: plain (4 x 1 column, all states) '
          f'{(K + 1) * t_one:.3f} s | Gauss-Newton batched, all states {t_gn_full:.3f} s | '
          f'Gauss-Newton batched, subsample {t_gn_sub:.3f} s')
    print(f'check: Gauss-Newton vs double-backward H v on all states, relative difference '
          f'{rel:.2e}')


if __name__ == '__main__':
    main()
