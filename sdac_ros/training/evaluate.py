"""Evaluation: run a policy for a fixed set of seeded episodes and print one table.

`sdac-eval --robot mini_cheetah [--policy PATH]` — 20 episodes of 500 steps, commands
drawn from the robot's training ranges with a fixed seed. The same function is what
`train_node` / the trainer run periodically. `--seeds 12345,1,2,3` and several `--policy`
files (a run's candidates) give one row per policy and seed, and per policy whether every
seed kept every limit without a fall: the held-out check before shipping.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from sdac_ros.training.errors import cli_errors

__all__ = ['EvalResult', 'evaluate', 'format_table', 'format_sweep', 'result_cells', 'main']


@dataclass
class EvalResult:
    """Aggregates over all evaluated episodes (per-step rates, per-episode returns)."""

    episodes: int
    steps: int
    mean_return: float           # mean over episodes of the undiscounted reward sum
    rms_vx: float                # RMS of v_x − v_x^cmd over all steps before a fall, m/s
    rms_wz: float                # RMS of ω_z − ω_z^cmd, rad/s
    cost_rates: list[float]      # per-step rate of each cost, averaged over all steps
    cost_limits: list[float]     # per-step limits (d_k·(1 − γ))
    cost_names: list[str]
    fall_rate: float             # fraction of episodes that ended fallen
    per_episode: list[dict] | None = None
    """One row per episode: its command (cmd_vx, cmd_wz), the achieved mean v_x and ω_z
    and the RMS errors before a fall, and whether it fell (what `--per-episode` prints)."""

    @property
    def limits_met(self) -> bool:
        return all(r <= lim for r, lim in zip(self.cost_rates, self.cost_limits))

    @property
    def safe(self) -> bool:
        """Every cost limit holds and no episode fell."""
        return self.limits_met and self.fall_rate == 0.0

    def to_dict(self) -> dict:
        d = asdict(self)
        d['limits_met'] = self.limits_met
        return d


def evaluate(act: Callable[[np.ndarray], np.ndarray], robot: str = 'mini_cheetah',
             episodes: int = 20, steps: int = 500, seed: int = 12345,
             task_overrides: dict | None = None, num_threads: int = 1) -> EvalResult:
    """Run `act` (obs (N, obs_dim) → actions (N, act_dim), deterministic) on `episodes`
    robots in parallel for `steps` control steps each."""
    from sdac_ros.task import LocomotionEnv, TaskConfig

    # commands from the robot's full ranges, whatever the training focused on; eq. 20's
    # tilt indicator, whatever training surrogate the policy was trained with; no pushes
    task_cfg = TaskConfig(**(task_overrides or {})).for_evaluation(episode_length=steps)
    env = LocomotionEnv(robot=robot, num_envs=episodes, config=task_cfg, seed=seed,
                        num_threads=num_threads)
    try:
        obs = env.reset(seed=seed)
        ret = np.zeros(episodes)
        cost_sum = np.zeros((episodes, env.num_costs))
        fallen = np.zeros(episodes, dtype=bool)
        cmd0 = env.commands.copy()
        ep = np.zeros((4, episodes))                      # Σ v_x, Σ ω_z, Σ e_vx², Σ e_wz²
        ep_n = np.zeros(episodes)
        for _ in range(steps):
            cmd = env.commands.copy()                      # (N, 3) vx, vy, wz of this episode
            res = env.step(act(obs))
            ret += res.reward
            cost_sum += res.costs
            state = env.last_state                         # state after the step (before reset)
            alive = ~(fallen | res.info['fallen'])
            vx, wz = state.base_lin_vel[:, 0], state.base_ang_vel[:, 2]
            ep += alive * np.stack([vx, wz, (vx - cmd[:, 0]) ** 2, (wz - cmd[:, 2]) ** 2])
            ep_n += alive
            fallen |= res.info['fallen']
            obs = res.obs
        n_err = max(ep_n.sum(), 1)                     # steps before a fall, all episodes
        k = np.maximum(ep_n, 1)
        rows = [{'cmd_vx': float(cmd0[i, 0]), 'cmd_wz': float(cmd0[i, 2]),
                 'mean_vx': float(ep[0, i] / k[i]), 'mean_wz': float(ep[1, i] / k[i]),
                 'rms_vx': float(np.sqrt(ep[2, i] / k[i])),
                 'rms_wz': float(np.sqrt(ep[3, i] / k[i])), 'fell': bool(fallen[i])}
                for i in range(episodes)]
        return EvalResult(
            episodes=episodes, steps=steps, mean_return=float(ret.mean()),
            rms_vx=float(np.sqrt(ep[2].sum() / n_err)),
            rms_wz=float(np.sqrt(ep[3].sum() / n_err)),
            cost_rates=[float(x) for x in cost_sum.mean(axis=0) / steps],
            cost_limits=[float(x) for x in env.cost_limits],
            cost_names=list(env.cost_names), fall_rate=float(fallen.mean()),
            per_episode=rows)
    finally:
        env.close()


def format_table(res: EvalResult, title: str = '') -> str:
    """The evaluation table, as printed by sdac-eval and written into policy cards."""
    lines = []
    if title:
        lines.append(title)
    lines.append('| metric | value | limit | ok |')
    lines.append('|---|---|---|---|')
    lines.append(f'| episodes × steps | {res.episodes} × {res.steps} | | |')
    lines.append(f'| mean return | {res.mean_return:.2f} | | |')
    lines.append(f'| RMS v_x − v_x^cmd (m/s) | {res.rms_vx:.3f} | 0.25 | '
                 f'{"yes" if res.rms_vx < 0.25 else "no"} |')
    lines.append(f'| RMS ω_z − ω_z^cmd (rad/s) | {res.rms_wz:.3f} | | |')
    for name, rate, lim in zip(res.cost_names, res.cost_rates, res.cost_limits):
        lines.append(f'| cost rate {name} | {rate:.4f} | {lim:.3f} | '
                     f'{"yes" if rate <= lim else "no"} |')
    lines.append(f'| fall rate | {res.fall_rate:.3f} | 0 | {"yes" if res.fall_rate == 0 else "no"} |')
    lines.append(f'| every cost limit holds | {"yes" if res.limits_met else "no"} | | |')
    return '\n'.join(lines)


def format_episodes(res: EvalResult) -> str:
    """Per-episode table, sorted by commanded v_x: where the tracking error comes from."""
    lines = ['| cmd v_x | mean v_x | RMS v_x | cmd ω_z | mean ω_z | RMS ω_z | fell |',
             '|---|---|---|---|---|---|---|']
    for r in sorted(res.per_episode or [], key=lambda r: r['cmd_vx']):
        lines.append(f"| {r['cmd_vx']:+.2f} | {r['mean_vx']:+.2f} | {r['rms_vx']:.3f} | "
                     f"{r['cmd_wz']:+.2f} | {r['mean_wz']:+.2f} | {r['rms_wz']:.3f} | "
                     f"{'yes' if r['fell'] else 'no'} |")
    return '\n'.join(lines)


def result_cells(res: EvalResult) -> str:
    """One result's cells of a per-seed table row: RMS v_x, RMS ω_z, each cost rate, the fall
    rate and whether every limit held without a fall (`format_sweep`, the cards' held-out
    table)."""
    return (f'{res.rms_vx:.3f} | {res.rms_wz:.3f} | '
            + ' | '.join(f'{r:.4f}' for r in res.cost_rates)
            + f' | {res.fall_rate:.3f} | {"yes" if res.safe else "no"}')


def format_sweep(groups: list[tuple[str, list[tuple[int, EvalResult]]]]) -> str:
    """One row per policy and seed (groups: per policy its name and (seed, result) pairs)
    and, for a policy with several seeds, a summary row: the mean RMS over its seeds and
    whether every seed kept every limit without a fall."""
    results = [res for _, runs in groups for _, res in runs]
    if not results:
        return ''
    names = results[0].cost_names
    lines = ['| policy | seed | RMS v_x | RMS ω_z | ' + ' | '.join(names)
             + ' | fall rate | every limit, no fall |',
             '|---|---|---|---|' + '---|' * len(names) + '---|---|']
    for name, runs in groups:
        for seed, res in runs:
            lines.append(f'| {name} | {seed} | {result_cells(res)} |')
        if len(runs) > 1:
            rs = [res for _, res in runs]
            lines.append(f'| {name} | all {len(rs)} | '
                         f'{float(np.mean([r.rms_vx for r in rs])):.3f} (mean) | '
                         f'{float(np.mean([r.rms_wz for r in rs])):.3f} (mean) | '
                         + ' | '.join('' for _ in names)
                         + f' | {max(r.fall_rate for r in rs):.3f} (max) | '
                         f'{"yes" if all(r.safe for r in rs) else "no"} |')
    return '\n'.join(lines)


def _seed_list(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.split(',') if s.strip()]
    except ValueError:
        raise ValueError(f'--seeds: expected comma-separated integers, got {text!r}') from None
    if not seeds:
        raise ValueError('--seeds: no seed given')
    return seeds


def _actor(policy, noise: bool, seed: int) -> Callable[[np.ndarray], np.ndarray]:
    """`policy`'s mean action, or with `noise` a ~ π(·|s) from a generator seeded by `seed`
    (the same draws for every policy with the same action size)."""
    if not noise:
        return lambda o: policy.act(o, deterministic=True)
    import torch
    gen = torch.Generator().manual_seed(seed)
    return lambda o: policy.act(o, deterministic=False, generator=gen)


@cli_errors('sdac-eval')
def main(argv: list[str] | None = None) -> int:
    from sdac_ros.agent import Policy
    from sim_bridge.paths import policies_dir

    p = argparse.ArgumentParser(prog='sdac-eval', description=__doc__.splitlines()[0])
    p.add_argument('--robot', default='mini_cheetah',
                   help='robot name or robot YAML; a variant (`base:` chain) also takes '
                        'its base robot\'s policies')
    p.add_argument('--policy', nargs='+', action='extend', default=None,
                   help='policy or checkpoint .safetensors, one or more; repeating the flag '
                        'adds more (default: policies/<robot>.safetensors)')
    p.add_argument('--episodes', type=int, default=20)
    p.add_argument('--steps', type=int, default=500)
    p.add_argument('--seed', type=int, default=12345)
    p.add_argument('--seeds', default=None,
                   help='comma-separated seeds, e.g. 12345,1,2,3 (replaces --seed): with '
                        'several policies or seeds, one row per policy and seed and a '
                        'summary per policy')
    p.add_argument('--noise', action='store_true',
                   help="act with the policy's own noise, a ~ π(·|s) drawn by a generator "
                        'seeded by each seed (the same draws for every policy): a '
                        'robustness check; default: the deterministic mean action, as the '
                        'cards are scored')
    p.add_argument('--json', default=None, help='also write the result(s) as JSON here')
    p.add_argument('--per-episode', action='store_true',
                   help='also print one row per episode (command, achieved velocity, error); '
                        'one policy and one seed only')
    args = p.parse_args(argv)
    from sim_bridge.robot import known_robots, load_robot
    spec = load_robot(args.robot)
    seeds = _seed_list(args.seeds) if args.seeds is not None else [args.seed]
    paths = ([Path(x) for x in args.policy] if args.policy
             else [policies_dir() / f'{spec.name}.safetensors'])
    for path in paths:
        if not path.is_file():
            print(f'sdac-eval: no policy at {path}', file=sys.stderr)
            return 2
    single = len(paths) == 1 and len(seeds) == 1
    if args.per_episode and not single:
        print('sdac-eval: --per-episode needs one policy and one seed', file=sys.stderr)
        return 2
    groups: list[tuple[str, list[tuple[int, EvalResult]]]] = []
    for path in paths:
        policy = Policy.from_file(path)
        trained_on = policy.info.get('robot')
        if trained_on is not None and trained_on != spec.name:
            if not spec.takes_policy_of(trained_on):
                # a robot outside config/robots: name the YAML it was trained with
                hint = (trained_on if trained_on in known_robots()
                        else policy.info.get('robot_file') or trained_on)
                print(f'sdac-eval: {path} was trained on robot {trained_on!r}, not '
                      f'{spec.name!r} (pass --robot {hint})', file=sys.stderr)
                return 2
            # a variant of the policy's robot: scored on the variant, as asked
            print(f'sdac-eval: {path} was trained on {trained_on!r}; {spec.name!r} is a '
                  f'variant of it', file=sys.stderr)
        task_overrides = policy.info.get('task', {})
        runs = [(seed, evaluate(_actor(policy, args.noise, seed), robot=args.robot,
                                episodes=args.episodes, steps=args.steps, seed=seed,
                                task_overrides=task_overrides)) for seed in seeds]
        groups.append((str(path), runs))
    mode = " (with the policy's own noise)" if args.noise else ''
    if single:
        res = groups[0][1][0][1]
        print(format_table(res, f'{spec.name}: {paths[0]}{mode}'))
        if args.per_episode:
            print()
            print(format_episodes(res))
    else:
        print(f'{spec.name}: {len(paths)} policies × seeds {seeds}{mode}')
        print(format_sweep(groups))
    if args.json:
        import json
        out = (res.to_dict() if single else
               [{'policy': name, 'seed': seed, **r.to_dict()}
                for name, runs in groups for seed, r in runs])
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
