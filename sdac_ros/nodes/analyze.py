"""analyze: plots and a summary table from a recorded bag or a training log.

    analyze BAG_DIR   [--out DIR] [--robot NAME] [--task key=value ...]
    analyze progress.csv | RUN_DIR [--out DIR] [--cost-limits a b c]

A rosbag2 directory (record_node or `ros2 bag record`) gives velocity_tracking.png (v_x, ω_z
vs command), cost_rates.png (the three costs recomputed with the task code vs their limits),
gait_diagram.png (planned vs measured stance) and summary.md (RMS tracking errors, cost rates
vs limits, fall indicator, topic counts). A training log (progress.csv, with eval.csv beside
it when present) gives learning_curves.png and summary.md. The summary is also printed.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Sequence

__all__ = ['main', 'analyze_bag', 'analyze_training_log', 'parse_overrides']


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """'key=value' strings → {key: YAML-parsed value}; ValueError on a malformed item."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition('=')
        if not sep or not key.strip():
            raise ValueError(f'expected key=value, got {item!r}')
        out[key.strip()] = yaml.safe_load(value)
    return out


def analyze_bag(bag: Path, out: Path, robot: str | None = None,
                task_overrides: dict[str, Any] | None = None, settle_s: float = 0.5,
                gait_window: tuple[float, float] | None = None,
                topic_names: dict[str, str] | None = None) -> tuple[str, list[Path]]:
    """(summary markdown, written files) of a recorded run."""
    import numpy as np

    from sdac_ros.analysis import bag as bagio
    from sdac_ros.analysis import plots
    from sdac_ros.analysis.metrics import markdown_table, run_metrics, summary_table
    from sdac_ros.analysis.series import (STATE_TOPICS, build_series, detect_robot,
                                         robot_hints)
    from sdac_ros.task import COST_NAMES, TaskConfig
    from sim_bridge.robot import load_robot

    names = {**STATE_TOPICS, **(topic_names or {})}
    counts = bagio.bag_topics(bag)
    topics = bagio.read_topics(bag, [names[k] for k in ('joint_states', 'imu', 'odom',
                                                         'foot_contacts', 'cmd_vel',
                                                         'diagnostics')])
    js = topics.get(names['joint_states'])
    if not js:
        raise ValueError(f"bag {bag} has no {names['joint_states']} messages; topics: "
                         f'{sorted(counts)}')
    hints = robot_hints(topics.get(names['diagnostics'], []))
    spec = load_robot(robot) if robot else detect_robot(list(js[0][1].name), hints)
    cfg = TaskConfig(**(task_overrides or {}))
    series = build_series(topics, spec.joint_names, spec.leg_names, names)
    metrics, costs, gait = run_metrics(series, spec, cfg, settle_s=settle_s)
    out.mkdir(parents=True, exist_ok=True)
    t = series.t
    files = [
        plots.plot_velocity_tracking(t, series.state.base_lin_vel, series.state.base_ang_vel,
                                     series.command, out / 'velocity_tracking.png'),
        plots.plot_cost_rates(t, np.nan_to_num(costs), cfg.cost_limits, COST_NAMES,
                              out / 'cost_rates.png'),
        plots.plot_gait_diagram(t, gait.planned, gait.measured, spec.leg_names,
                                out / 'gait_diagram.png', gait_window),
    ]
    text = (f'# Run summary: {bag}\n\n' + summary_table(metrics) + '\n\n## Topics\n\n'
            + markdown_table(['topic', 'type', 'messages'],
                             [[k, v.msgtype, v.count] for k, v in sorted(counts.items())])
            + '\n')
    (out / 'summary.md').write_text(text)
    files.append(out / 'summary.md')
    return text, files


def analyze_training_log(path: Path, out: Path, cost_limits: Sequence[float] | None = None,
                         task_overrides: dict[str, Any] | None = None
                         ) -> tuple[str, list[Path]]:
    """(summary markdown, written files) of a training log (progress.csv [+ eval.csv])."""
    from sdac_ros.analysis import plots
    from sdac_ros.analysis.metrics import training_summary
    from sdac_ros.analysis.training_log import (cost_names_in, find_training_logs,
                                                read_csv_columns)
    from sdac_ros.task import COST_NAMES, TaskConfig

    progress_path, eval_path = find_training_logs(path)
    progress = read_csv_columns(progress_path)
    evals = read_csv_columns(eval_path) if eval_path else None
    found = cost_names_in(progress)
    names = [n for n in COST_NAMES if n in found] or found
    if cost_limits:
        limits = [float(v) for v in cost_limits]
        if len(limits) != len(names):
            raise ValueError(f'{len(limits)} cost limits given for the costs {names}')
    else:
        known = dict(zip(COST_NAMES, TaskConfig(**(task_overrides or {})).cost_limits))
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ValueError(f'no default limit for the costs {unknown}; pass --cost-limits')
        limits = [known[n] for n in names]
    out.mkdir(parents=True, exist_ok=True)
    files = [plots.plot_learning_curves(progress, evals, names, limits,
                                        out / 'learning_curves.png')]
    text = (f'# Training summary: {progress_path}\n\n'
            + training_summary(progress, evals, names, limits) + '\n')
    (out / 'summary.md').write_text(text)
    files.append(out / 'summary.md')
    return text, files


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='analyze', description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog='\n'.join(__doc__.splitlines()[2:]))
    p.add_argument('input', help='rosbag2 directory, training log CSV, or run folder')
    p.add_argument('--out', help='output folder (default: <bag>_analysis or '
                   '<run folder>/analysis)')
    p.add_argument('--robot', help='robot name or YAML (default: found from the joint names)')
    p.add_argument('--task', nargs='*', default=[], metavar='KEY=VALUE',
                   help='TaskConfig overrides the run used, e.g. gait_frequency=10')
    p.add_argument('--cost-limits', nargs='+', type=float, metavar='LIMIT',
                   help='cost-rate limits of a training log (default: TaskConfig)')
    p.add_argument('--settle', type=float, default=0.5,
                   help='seconds at the start left out of the tracking RMS (default 0.5)')
    p.add_argument('--gait-window', nargs=2, type=float, metavar=('T0', 'T1'),
                   help='time window of the gait diagram, s (default: the first 3 s)')
    p.add_argument('--topic', nargs='*', default=[], metavar='ROLE=NAME',
                   help='topic names, roles: joint_states imu odom foot_contacts cmd_vel '
                   'diagnostics')
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    src = Path(args.input)
    try:
        task = parse_overrides(args.task)
        if src.is_dir() and (src / 'metadata.yaml').is_file():
            out = Path(args.out) if args.out else src.with_name(src.name + '_analysis')
            roles = {k: str(v) for k, v in parse_overrides(args.topic).items()}
            text, files = analyze_bag(src, out, args.robot, task, args.settle,
                                      tuple(args.gait_window) if args.gait_window else None,
                                      roles)
        elif src.suffix == '.csv' or (src.is_dir() and (src / 'progress.csv').is_file()):
            folder = src if src.is_dir() else src.parent
            out = Path(args.out) if args.out else folder / 'analysis'
            text, files = analyze_training_log(src, out, args.cost_limits, task)
        else:
            raise FileNotFoundError(f'{src} is neither a rosbag2 directory (metadata.yaml) nor '
                                    'a training log (progress.csv)')
    except (FileNotFoundError, KeyError, ValueError, TypeError) as exc:
        print(f'analyze: {exc}', file=sys.stderr)
        return 2
    print(text)
    for f in files:
        print(f'wrote {f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
