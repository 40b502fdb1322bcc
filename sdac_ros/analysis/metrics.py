"""Metrics of a recorded run, recomputed with the task code (sdac_ros.task), and of a
training log; a summary table as markdown.

Costs of a run are those the policy_node computes in collect mode: C1 tilt from the IMU
orientation, C2 CoM height below b (Pinocchio `CenterOfMass` from /odom + /joint_states), C3
contact timing from the gait clock (t since the episode's first state, the robot's phase
offsets) against /foot_contacts. A fall is the model's own test: base height below
`fall_height` or the base z-axis pointing down.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from sdac_ros.analysis.series import RunSeries, episode_starts, gait_time

__all__ = ['RunMetrics', 'GaitContacts', 'gait_contacts', 'run_costs', 'rms',
           'tracking_errors', 'fall_indicator', 'run_metrics', 'summary_table',
           'markdown_table', 'training_summary']


@dataclass
class GaitContacts:
    """Planned and measured stance of every leg. (T, n_legs) bool, True = foot on the ground."""

    planned: np.ndarray
    measured: np.ndarray
    gait_t: np.ndarray          # (T,) s since the episode start (the gait clock)
    episode_starts: np.ndarray  # (E,) sample indices where the gait clock restarts


def gait_contacts(series: RunSeries, phase_offsets: np.ndarray, frequency: float
                  ) -> GaitContacts:
    """ξ planned from the gait clock (eq. 19: stance where ξ = −1) and ξ̂ measured."""
    from sdac_ros.task import central_phases, planned_contact

    starts = episode_starts(series.stamp_ns, series.state.base_pos)
    t = gait_time(series.stamp_ns, starts)
    # φ_i(t) = φ_i0 + f·t, then ξ = −1 (stance) where sin φ > 0
    xi = planned_contact(central_phases(t, np.asarray(phase_offsets, float), frequency))
    return GaitContacts(planned=xi < 0.0, measured=series.state.foot_contact.copy(),
                        gait_t=t, episode_starts=starts)


def run_costs(series: RunSeries, spec: Any, task_config: Any = None, com_fn: Any = None
              ) -> np.ndarray:
    """(T, 3) per-sample costs (C1, C2, C3) with the task's `costs`; C3 is NaN when the run has
    no /foot_contacts. com_fn(state) → (T, 3) CoM (default: CenterOfMass(spec))."""
    from sdac_ros.task import CenterOfMass, TaskConfig, costs

    # eq. 20's costs: a training surrogate of the tilt cost is not what a run is scored by
    cfg = (task_config or TaskConfig()).for_evaluation()
    com_fn = com_fn or CenterOfMass(spec)
    gait = gait_contacts(series, spec.gait_phase_offsets, cfg.gait_frequency)
    com_z = np.asarray(com_fn(series.state))[:, 2]                      # (T,) m
    c = costs(series.state, gait.gait_t, com_z, np.asarray(spec.gait_phase_offsets, float),
              spec.tilt_threshold, spec.com_height_threshold, cfg)       # (T, 3)
    if not series.has_contacts:
        c[:, 2] = np.nan
    return c


def rms(x: np.ndarray) -> float:
    """Root mean square (nan for an empty array)."""
    x = np.asarray(x, dtype=np.float64)
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def tracking_errors(series: RunSeries, settle_s: float = 0.0) -> dict[str, float]:
    """RMS of v_x − v_x^cmd (m/s), v_y − v_y^cmd (m/s), ω_z − ω_z^cmd (rad/s), base frame,
    over the samples after the first `settle_s` seconds."""
    keep = series.t >= settle_s
    v, w, cmd = series.state.base_lin_vel[keep], series.state.base_ang_vel[keep], \
        series.command[keep]
    return {'rms_vx': rms(v[:, 0] - cmd[:, 0]), 'rms_vy': rms(v[:, 1] - cmd[:, 1]),
            'rms_wz': rms(w[:, 2] - cmd[:, 2])}


def fall_indicator(series: RunSeries, fall_height: float) -> tuple[bool, float]:
    """(fell, time of the first fall s or nan): base below fall_height or base z-axis down."""
    from sdac_ros.task import tilt_cos

    # fallen: z-axis pointing down (cos < 0) or base too low
    fallen = (tilt_cos(series.state.base_quat) < 0.0) | (series.state.base_pos[:, 2]
                                                         < fall_height)
    if not fallen.any():
        return False, math.nan
    return True, float(series.t[int(np.argmax(fallen))])


@dataclass
class RunMetrics:
    """Everything the summary of a recorded run reports."""

    duration_s: float
    samples: int
    episodes: int
    tracking: dict[str, float]
    cost_names: tuple[str, ...]
    cost_rates: np.ndarray          # (3,) mean per-step cost (nan: unknown)
    cost_limits: np.ndarray         # (3,)
    fell: bool
    fall_time: float
    has_command: bool
    contact_match: float            # fraction of (sample, leg) where measured == planned
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def limits_met(self) -> bool:
        ok = self.cost_rates <= self.cost_limits
        return bool(np.all(ok | np.isnan(self.cost_rates)))


def run_metrics(series: RunSeries, spec: Any, task_config: Any = None, com_fn: Any = None,
                settle_s: float = 0.0) -> tuple[RunMetrics, np.ndarray, GaitContacts]:
    """(metrics, per-sample costs (T, 3), gait contacts) of a recorded run."""
    from sdac_ros.task import COST_NAMES, TaskConfig

    cfg = task_config or TaskConfig()
    c = run_costs(series, spec, cfg, com_fn)
    gait = gait_contacts(series, spec.gait_phase_offsets, cfg.gait_frequency)
    fell, t_fall = fall_indicator(series, spec.fall_height)
    match = float(np.mean(gait.planned == gait.measured)) if series.has_contacts else math.nan
    m = RunMetrics(duration_s=float(series.t[-1]), samples=len(series),
                   episodes=len(gait.episode_starts), tracking=tracking_errors(series, settle_s),
                   cost_names=tuple(COST_NAMES), cost_rates=np.nanmean(c, axis=0)
                   if series.has_contacts else np.r_[c[:, :2].mean(axis=0), np.nan],
                   cost_limits=np.asarray(cfg.cost_limits, dtype=np.float64), fell=fell,
                   fall_time=t_fall, has_command=series.has_command, contact_match=match,
                   extra={'robot': spec.name})
    return m, c, gait


def _fmt(x: Any) -> str:
    if isinstance(x, bool):
        return 'yes' if x else 'no'
    if isinstance(x, (int, np.integer)):
        return f'{int(x):,d}'
    if isinstance(x, (float, np.floating)):
        return 'n/a' if math.isnan(x) else f'{x:.4g}'
    return str(x)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub markdown table (also readable as plain text)."""
    cells = [[str(h) for h in header]] + [[_fmt(v) for v in row] for row in rows]
    widths = [max(len(r[j]) for r in cells) for j in range(len(header))]

    def line(r: list[str]) -> str:
        return '| ' + ' | '.join(c.ljust(w) for c, w in zip(r, widths)) + ' |'

    sep = '|' + '|'.join('-' * (w + 2) for w in widths) + '|'
    return '\n'.join([line(cells[0]), sep] + [line(r) for r in cells[1:]])


def summary_table(m: RunMetrics) -> str:
    """Markdown summary of a run: tracking RMS, cost rates vs limits, fall indicator."""
    rows: list[list[Any]] = [
        ['robot', m.extra.get('robot', ''), '', ''],
        ['duration (s)', m.duration_s, '', ''],
        ['state samples', m.samples, '', ''],
        ['episodes (gait clock restarts)', m.episodes, '', ''],
    ]
    note = '' if m.has_command else 'no /cmd_vel: command 0'
    units = {'rms_vx': 'm/s', 'rms_vy': 'm/s', 'rms_wz': 'rad/s'}
    for key, value in m.tracking.items():
        rows.append([f'RMS error {key[4:]} ({units[key]})', value, '', note])
    for name, rate, lim in zip(m.cost_names, m.cost_rates, m.cost_limits):
        status = 'n/a' if math.isnan(rate) else ('ok' if rate <= lim else 'OVER')
        rows.append([f'cost rate {name}', float(rate), float(lim), status])
    rows.append(['contact match (planned = measured)', m.contact_match, '', ''])
    rows.append(['fell', m.fell, '', '' if not m.fell else f'at {m.fall_time:.2f} s'])
    return markdown_table(['metric', 'value', 'limit', 'status'], rows)


def training_summary(progress: dict[str, np.ndarray], evals: dict[str, np.ndarray] | None,
                     cost_names: Sequence[str], cost_limits: Sequence[float],
                     tail: float = 0.1) -> str:
    """Markdown summary of a training log: final steps/updates/time, reward and cost rates
    (mean of the last `tail` fraction of rows) against the limits, and the last evaluation."""
    n = len(next(iter(progress.values()))) if progress else 0
    if n == 0:
        raise ValueError('the training log has no rows')
    k = max(1, int(math.ceil(n * tail)))

    def last(key: str) -> float:
        # mean of the last k rows
        return float(np.nanmean(progress[key][-k:])) if key in progress else math.nan

    def final(key: str) -> float:
        return progress[key][-1] if key in progress else math.nan

    rows: list[list[Any]] = [
        ['log rows', n, '', ''],
        ['env steps', int(final('steps')) if 'steps' in progress else 'n/a', '', ''],
        ['updates', int(final('updates')) if 'updates' in progress else 'n/a', '', ''],
        ['training time (min)', final('time') / 60.0 if 'time' in progress else math.nan,
         '', ''],
        [f'reward per step (last {k} rows)', last('reward_per_step'), '', ''],
    ]
    for name, lim in zip(cost_names, cost_limits):
        rate = last(f'cost_{name}')
        status = 'n/a' if math.isnan(rate) else ('ok' if rate <= lim else 'OVER')
        rows.append([f'cost rate {name} (last {k} rows)', rate, float(lim), status])
    if 'fall_rate' in progress:
        rows.append([f'fall rate (last {k} rows)', last('fall_rate'), '', ''])
    # the share of recovery steps (gradient integration, some F_k > d_k: the reward does not
    # act) among the policy steps; a run stuck near 1 is bound by its constraints. From the
    # per-round counts round/recovery and round/trust_region (every update) where a row has
    # them, else from the one-hot step/<kind> of the round's last update (older logs)
    if 'round/recovery' in progress or 'step/recovery' in progress:
        def column(key: str) -> np.ndarray:
            return np.asarray(progress.get(key, np.full(n, np.nan)), dtype=np.float64)

        recovery = np.nan_to_num(column('step/recovery'))
        reward = np.nan_to_num(column('step/trust_region'))
        counts = column('round/recovery')
        counted = ~np.isnan(counts)
        recovery[counted] = counts[counted]
        reward[counted] = np.nan_to_num(column('round/trust_region'))[counted]

        def share(sel: slice) -> float:
            steps = (recovery + reward)[sel].sum()
            return float(recovery[sel].sum() / steps) if steps > 0 else math.nan

        rows.append(['recovery share of policy steps (all rows)', share(slice(None)), '', ''])
        rows.append([f'recovery share of policy steps (last {k} rows)', share(slice(-k, None)),
                     '', ''])
    if evals and len(next(iter(evals.values()))):
        rows.append(['last eval at steps', int(evals['steps'][-1]) if 'steps' in evals
                     else 'n/a', '', ''])
        for key in ('mean_return', 'rms_vx', 'rms_wz', 'fall_rate'):
            if key in evals:
                rows.append([f'eval {key}', float(evals[key][-1]), '', ''])
        for name, lim in zip(cost_names, cost_limits):
            if f'cost_{name}' in evals:
                rate = float(evals[f'cost_{name}'][-1])
                rows.append([f'eval cost rate {name}', rate, float(lim),
                             'ok' if rate <= lim else 'OVER'])
    return markdown_table(['metric', 'value', 'limit', 'status'], rows)
