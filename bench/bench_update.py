"""Time one SDAC update at the paper's settings and at the 'fast' preset, in one run.

Locomotion sizes: obs 119, act 12, K = 3 costs, 5 streams. Prints the split into TD(λ)
target atoms (critic forward at s', a'), TD(λ) targets (the recursion), critic epochs and the
policy step (gradients, trust-region direction, line search), and the ratio of the vectorised
TD(λ) targets to the literal per-sample, per-signal loop (timed on a subsample, extrapolated).

    python bench/bench_update.py            # full: one paper update (~1 min on 2 cores)
    python bench/bench_update.py --quick    # 2 paper critic epochs, extrapolated to 20
"""
from __future__ import annotations

import os

# OpenMP threads that spin while waiting cost 4–25× on small ops when the 2 cores are shared
# (measured: policy direction 5.2 s → 0.24 s at the fast preset); must precede `import torch`
os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')

import argparse  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from sdac_ros.agent import SDAC, SDACConfig  # noqa: E402
from sdac_ros.agent.td_lambda import td_lambda_targets, td_lambda_targets_reference  # noqa: E402

OBS, ACT, K, STREAMS = 119, 12, 3, 5


def filled_agent(cfg: SDACConfig, device: str) -> SDAC:
    """An agent whose replay holds enough synthetic trajectories for one batch."""
    agent = SDAC(OBS, ACT, K, cfg, num_streams=STREAMS, device=device)
    rng = np.random.default_rng(0)
    steps = cfg.batch_size // STREAMS + 2 * cfg.segment_length
    for s in range(STREAMS):
        obs = rng.normal(size=(steps, OBS))
        agent.add_segment(s, {
            'obs': obs, 'action': rng.uniform(-0.99, 0.99, (steps, ACT)),
            'mu_logp': rng.normal(-5.0, 1.0, steps), 'reward': rng.normal(-0.5, 0.2, steps),
            'costs': (rng.random((steps, K)) < 0.05).astype(float),
            'terminated': np.zeros(steps, bool), 'truncated': (np.arange(steps) % 500) == 499,
            'next_obs': np.roll(obs, -1, axis=0)})
    return agent


def time_update(name: str, cfg: SDACConfig, device: str, epochs_scale: float = 1.0) -> dict:
    agent = filled_agent(cfg, device)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        stats = agent.update()
    stats['time/critic'] *= epochs_scale
    stats['time/total'] = sum(stats[k] for k in ('time/td_forward', 'time/td_targets',
                                                 'time/critic', 'time/policy'))
    c = cfg
    note = f' (×{epochs_scale:g} from {c.critic_epochs} epochs)' if epochs_scale != 1 else ''
    print(f'[{name}] batch {c.batch_size} ({c.batch_size // c.segment_length} segments × '
          f'{c.segment_length}), hidden {c.critic_hidden}, critic epochs '
          f'{round(c.critic_epochs * epochs_scale)}, K={K}, obs {OBS}, act {ACT}, '
          f'Fisher subsample {c.fisher_subsample:g}')
    print(f'  full update              {stats["time/total"]:8.3f} s')
    rate = critic_epoch_gflop(c) * c.critic_epochs * epochs_scale / stats['time/critic']
    print(f'  critic epochs            {stats["time/critic"]:8.3f} s{note} '
          f'({rate:.0f} GFLOP/s achieved)')
    print(f'  TD(λ) target atoms       {stats["time/td_forward"]:8.3f} s  (critic forward at '
          f"s', a' ~ π, ρ)")
    print(f'  TD(λ) targets            {stats["time/td_targets"]:8.3f} s  (recursion, all '
          f'{K + 1} signals)')
    print(f'  policy step              {stats["time/policy"]:8.3f} s  = gradients '
          f'{stats["time/policy_gradients"]:.3f} + direction (FVP/CG/QP) '
          f'{stats["time/policy_direction"]:.3f} + line search {stats["time/line_search"]:.3f}'
          f' ({stats["line_search/backtracks"]:.0f} backtracks, '
          f'{"accepted" if stats["line_search/accepted"] else "no step"})')
    return stats


def time_td(batch: int, length: int, signals: int, atoms: int, ref_pairs: int) -> None:
    """Vectorised TD(λ) targets vs the literal per-sample loop on `ref_pairs` (segment,
    signal) pairs, extrapolated to the whole batch."""
    b = batch // length
    g = torch.Generator().manual_seed(0)
    r = torch.randn(b, length, signals, generator=g)
    z = torch.randn(b, length, signals, 2 * atoms, generator=g)
    rho = torch.rand(b, length, generator=g) * 1.5
    term = torch.zeros(b, length, dtype=torch.bool)
    trunc = torch.rand(b, length, generator=g) < 0.01
    def timed(loop: str) -> float:
        td_lambda_targets(r, z, rho, term, trunc, 0.99, 0.97, 2 * atoms, loop=loop)  # warm up
        reps = 3
        t0 = time.perf_counter()
        for _ in range(reps):
            td_lambda_targets(r, z, rho, term, trunc, 0.99, 0.97, 2 * atoms, loop=loop)
        return (time.perf_counter() - t0) / reps

    t_torch = timed('torch')
    t_vec = timed('numpy')
    n_seg = max(1, ref_pairs)
    t0 = time.perf_counter()
    td_lambda_targets_reference(r[:n_seg, :, :1].numpy(), z[:n_seg, :, :1].numpy(),
                                rho[:n_seg].numpy(), term[:n_seg].numpy(), trunc[:n_seg].numpy(),
                                0.99, 0.97, 2 * atoms)
    t_ref = (time.perf_counter() - t0) / n_seg * b * signals               # extrapolated
    print(f'[TD(λ) targets] {batch} samples × {signals} signals, {2 * atoms} atoms: vectorised '
          f'{t_vec:.3f} s, per-sample loop {t_ref:.1f} s (extrapolated from {n_seg} '
          f'segment·signal pairs of {b * signals}) → ratio vectorised/loop = '
          f'1/{t_ref / t_vec:.0f}; the torch time loop (what a GPU runs) {t_torch:.3f} s on '
          f'this CPU → numpy/torch = {t_vec / t_torch:.2f}')


def matmul_probe() -> float:
    """GFLOP/s of a (10000 × 512)·(512 × 512) fp32 matmul right now (machine load changes it)."""
    a, b = torch.randn(10_000, 512), torch.randn(512, 512)
    a @ b
    reps = 10
    t0 = time.perf_counter()
    for _ in range(reps):
        a @ b
    return 2 * 10_000 * 512 * 512 * reps / (time.perf_counter() - t0) / 1e9


def critic_epoch_gflop(cfg: SDACConfig) -> float:
    """Arithmetic of one critic epoch (forward + backward ≈ 3 × forward), GFLOP."""
    sizes = [OBS + ACT, *cfg.critic_hidden, cfg.n_atoms]
    per_sample = sum(2 * i * o for i, o in zip(sizes[:-1], sizes[1:]))
    return 3 * per_sample * (K + 1) * cfg.n_critics * cfg.batch_size / 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true',
                        help='2 paper critic epochs (extrapolated), smaller reference subsample')
    parser.add_argument('--device', default='cpu', help="'cpu', 'cuda' or 'auto'")
    parser.add_argument('--threads', type=int, default=None, help='torch.set_num_threads')
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f'device {args.device}, torch {torch.__version__}, threads {torch.get_num_threads()}, '
          f'OMP_WAIT_POLICY={os.environ.get("OMP_WAIT_POLICY")}, '
          f'matmul probe {matmul_probe():.0f} GFLOP/s')
    paper = SDACConfig.preset('paper', random_start_steps=0)
    fast = SDACConfig.preset('fast', random_start_steps=0)
    scale = 1.0
    if args.quick:
        paper = SDACConfig.from_dict({'critic_epochs': 2}, base=paper)
        scale = 10.0
    time_td(10_000, paper.segment_length, K + 1, paper.n_atoms, 1 if args.quick else 4)
    s_paper = time_update('paper', paper, args.device, scale)
    s_fast = time_update('fast', fast, args.device)
    print(f'[ratios] paper/fast update {s_paper["time/total"] / s_fast["time/total"]:.1f}×; '
          f'paper: critic {s_paper["time/critic"] / s_paper["time/total"]:.0%}, '
          f'policy {s_paper["time/policy"] / s_paper["time/total"]:.0%}, TD(λ) targets '
          f'{s_paper["time/td_targets"] / s_paper["time/total"]:.1%} of the update')
    print(f'[probe] matmul now {matmul_probe():.0f} GFLOP/s')
    print(f'[targets] TD(λ) targets < 0.2 s: {s_paper["time/td_targets"]:.3f} s '
          f'{"OK" if s_paper["time/td_targets"] < 0.2 else "MISSED"}; policy step < 2 s: '
          f'{s_paper["time/policy"]:.2f} s {"OK" if s_paper["time/policy"] < 2 else "MISSED"}')


if __name__ == '__main__':
    main()
