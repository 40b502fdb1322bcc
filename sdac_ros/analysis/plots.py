"""PNG plots of a recorded run and of a training log (matplotlib, Agg backend: no display).

Every function takes arrays, writes one PNG and returns its path.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

__all__ = ['moving_average', 'running_mean', 'plot_velocity_tracking', 'plot_cost_rates',
           'plot_gait_diagram', 'plot_learning_curves', 'stance_intervals']


def _pyplot():
    import matplotlib
    matplotlib.use('Agg', force=True)
    import matplotlib.pyplot as plt
    return plt


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over `window` samples (shorter at the start), same length as x, (T, ...)."""
    x = np.asarray(x, dtype=np.float64)
    window = max(1, int(window))
    csum = np.cumsum(np.concatenate([np.zeros((1,) + x.shape[1:]), x]), axis=0)
    idx = np.arange(1, len(x) + 1)
    lo = np.maximum(idx - window, 0)
    count = (idx - lo).reshape((-1,) + (1,) * (x.ndim - 1))
    return (csum[idx] - csum[lo]) / count


def running_mean(x: np.ndarray) -> np.ndarray:
    """Mean of x[0..k] for every k, (T, ...)."""
    x = np.asarray(x, dtype=np.float64)
    count = np.arange(1, len(x) + 1).reshape((-1,) + (1,) * (x.ndim - 1))
    return np.cumsum(x, axis=0) / count


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def plot_velocity_tracking(t: np.ndarray, lin_vel: np.ndarray, ang_vel: np.ndarray,
                           command: np.ndarray, path: str | Path) -> Path:
    """v_x and ω_z of the base (base frame) against the command over time.

    t (T,) s; lin_vel, ang_vel, command (T, 3) (command [vx, vy, wz])."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    axes[0].plot(t, lin_vel[:, 0], label='measured $v_x$', lw=1.0)
    axes[0].step(t, command[:, 0], where='post', label='command $v_x$', lw=1.5, color='k')
    axes[0].set_ylabel('$v_x$ (m/s)')
    axes[1].plot(t, ang_vel[:, 2], label='measured $\\omega_z$', lw=1.0)
    axes[1].step(t, command[:, 2], where='post', label='command $\\omega_z$', lw=1.5,
                 color='k')
    axes[1].set_ylabel('$\\omega_z$ (rad/s)')
    axes[1].set_xlabel('time (s)')
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc='upper right', fontsize=8)
    axes[0].set_title('velocity tracking')
    return _save(fig, path)


def plot_cost_rates(t: np.ndarray, costs: np.ndarray, limits: Sequence[float],
                    names: Sequence[str], path: str | Path, window: int = 50) -> Path:
    """The K cost rates over time (moving average over `window` samples and running mean)
    against their limits (dashed). t (T,) s (or steps); costs (T, K)."""
    plt = _pyplot()
    k = costs.shape[1]
    fig, axes = plt.subplots(k, 1, figsize=(9, 2.2 * k + 0.6), sharex=True, squeeze=False)
    ma, rm = moving_average(costs, window), running_mean(costs)
    for j in range(k):
        ax = axes[j, 0]
        ax.plot(t, ma[:, j], lw=1.0, label=f'moving average ({window} samples)')
        ax.plot(t, rm[:, j], lw=1.5, label='running mean')
        ax.axhline(limits[j], ls='--', color='r', lw=1.2, label=f'limit {limits[j]:g}')
        ax.set_ylabel(f'{names[j]}')
        ax.grid(alpha=0.3)
        ax.legend(loc='upper right', fontsize=7)
    axes[0, 0].set_title('cost rates vs limits')
    axes[-1, 0].set_xlabel('time (s)')
    return _save(fig, path)


def stance_intervals(t: np.ndarray, stance: np.ndarray, dt: float) -> list[tuple[float, float]]:
    """(start, width) of every run of True in `stance` (T,), each sample lasting dt s."""
    s = np.asarray(stance, dtype=bool)
    if not s.any():
        return []
    edges = np.diff(np.concatenate([[0], s.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(float(t[a]), float(t[b - 1] - t[a] + dt)) for a, b in zip(starts, ends)]


def plot_gait_diagram(t: np.ndarray, planned: np.ndarray, measured: np.ndarray,
                      leg_names: Sequence[str], path: str | Path,
                      window: tuple[float, float] | None = None) -> Path:
    """Gait diagram: per leg, planned stance (gait clock) above measured stance
    (/foot_contacts) as bars. t (T,) s; planned, measured (T, n_legs) bool (True = stance).
    window (t0, t1) s restricts the time axis (default: the first 3 s with data)."""
    plt = _pyplot()
    t = np.asarray(t, dtype=np.float64)
    if window is None:
        window = (float(t[0]), float(min(t[-1], t[0] + 3.0)))
    keep = (t >= window[0]) & (t <= window[1])
    tk = t[keep]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.02
    n = len(leg_names)
    fig, ax = plt.subplots(figsize=(9, 0.7 * n + 1.2))
    for i, leg in enumerate(leg_names):
        y = (n - 1 - i) * 1.0
        ax.broken_barh(stance_intervals(tk, planned[keep, i], dt), (y + 0.52, 0.36),
                       facecolors='tab:gray', label='planned' if i == 0 else None)
        ax.broken_barh(stance_intervals(tk, measured[keep, i], dt), (y + 0.12, 0.36),
                       facecolors='tab:blue', label='measured' if i == 0 else None)
    ax.set_yticks([(n - 1 - i) + 0.5 for i in range(n)])
    ax.set_yticklabels(list(leg_names))
    ax.set_ylim(0, n)
    ax.set_xlim(window)
    ax.set_xlabel('time (s)')
    ax.set_title('gait diagram: stance phases (grey planned, blue measured)')
    ax.legend(loc='upper right', fontsize=8)
    ax.grid(axis='x', alpha=0.3)
    return _save(fig, path)


def plot_learning_curves(progress: dict[str, np.ndarray], evals: dict[str, np.ndarray] | None,
                         cost_names: Sequence[str], cost_limits: Sequence[float],
                         path: str | Path) -> Path:
    """Reward per step and the cost rates vs limits over environment steps (training rows),
    with the evaluation results (markers) when present."""
    plt = _pyplot()
    x = progress.get('steps', np.arange(len(next(iter(progress.values())))))
    k = len(cost_names)
    fig, axes = plt.subplots(k + 1, 1, figsize=(9, 2.2 * (k + 1) + 0.6), sharex=True)
    have_eval = bool(evals) and 'steps' in evals and len(evals['steps']) > 0
    ax = axes[0]
    if 'reward_per_step' in progress:
        ax.plot(x, progress['reward_per_step'], lw=1.2, label='train reward / step')
    if have_eval and 'mean_return' in evals:
        ax2 = ax.twinx()
        ax2.plot(evals['steps'], evals['mean_return'], 'o-', color='tab:green', ms=3,
                 lw=1.0, label='eval return')
        ax2.set_ylabel('eval return')
        ax2.legend(loc='lower right', fontsize=7)
    ax.set_ylabel('reward / step')
    ax.set_title('learning curves')
    for j, (name, lim) in enumerate(zip(cost_names, cost_limits)):
        ax = axes[j + 1]
        key = f'cost_{name}'
        if key in progress:
            ax.plot(x, progress[key], lw=1.2, label=f'train {name}')
        if have_eval and key in evals:
            ax.plot(evals['steps'], evals[key], 'o-', ms=3, lw=1.0, label=f'eval {name}')
        ax.axhline(lim, ls='--', color='r', lw=1.2, label=f'limit {lim:g}')
        ax.set_ylabel(name)
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc='upper right', fontsize=7)
    axes[-1].set_xlabel('environment steps')
    return _save(fig, path)
