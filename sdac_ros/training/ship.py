"""`sdac-ship`: turn a training run into a shipped policy.

Reads `RUN/checkpoint.safetensors`, exports the actor + normaliser as
`policies/<robot>.safetensors` (with the robot, the task settings and the training facts in
its metadata), evaluates it with `sdac-eval`'s protocol and writes the metadata card
`policies/<robot>.md` (preset, steps, wall time, machine, evaluation table, seed).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from datetime import datetime, timezone
from pathlib import Path

from sdac_ros.training.errors import cli_errors

__all__ = ['ship', 'main']


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in open('/proc/cpuinfo'):
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return f'{os.cpu_count()} cores, {cpu}'


def _lineage_lines(trainer: dict) -> list[str]:
    """Card lines for a run warm-started (init_from) from other runs' checkpoints."""
    lines = []
    for seg in trainer.get('lineage', []):
        if seg.get('policy'):
            lines.append(f'- warm start: actor and observation normaliser from the policy '
                         f'`{seg["from"]}` (trained {seg.get("policy_steps") or 0:,d} steps, '
                         f'preset `{seg.get("preset")}`); critics trained from scratch here, '
                         f'and the step count above is this run\'s only')
            continue
        lines.append(f'- warm start: the first {seg["steps"]:,d} steps are `{seg["from"]}` '
                     f'(preset `{seg.get("preset")}`, overrides '
                     f'`{json.dumps(seg.get("sdac", {}))}`); the overrides above apply after')
    init = trainer.get('train_config', {}).get('init_from')
    if init and not lines:
        lines.append(f'- warm start: from `{init}`; its settings apply before the branch point')
    return lines


def _schedule_lines(schedule: dict) -> list[str]:
    """Card line for a run whose log σ cap was annealed (TrainConfig.log_std_max_schedule;
    keys are env steps, strings once stored as JSON)."""
    if not schedule:
        return []
    steps = ', '.join(f'log σ ≤ {float(v):g} from {int(k):,d} steps'
                      for k, v in sorted(schedule.items(), key=lambda kv: int(kv[0])))
    return [f'- exploration noise annealed (`log_std_max_schedule`): {steps}']


def _explorer_lines(train_cfg: dict) -> list[str]:
    """Card line for a run whose fleet had wider-noise explorers (TrainConfig.explorers)."""
    k = int(train_cfg.get('explorers') or 0)
    if not k:
        return []
    delta = float(train_cfg.get('explorer_log_std_offset', 1.0))
    states = ('; the policy step used the other robots\' states only'
              if train_cfg.get('explorer_states') == 'drop' else '')
    push = float(train_cfg.get('explorer_push') or 0.0)
    pushed = (f', their mean moved by {push:g} along the reward critics\' ascent'
              if push > 0 else '')
    return [f'- explorers: {k} of {train_cfg.get("num_envs")} training robots acted with '
            f'σ·e^{delta:g}{pushed} (data collection only; the policy acts with its own '
            f'σ{states})']


def _safeguard_lines(train_cfg: dict) -> list[str]:
    """Card lines for the training safeguards outside the paper's method
    (TrainConfig.step_check_robots, TrainConfig.rollback_unsafe)."""
    lines = []
    n = int(train_cfg.get('step_check_robots') or 0)
    if n:
        lines.append(f'- step check (outside the paper): each policy step was taken only if a '
                     f'{train_cfg.get("step_check_steps", 250)}-step MuJoCo rollout on {n} '
                     f'robots (noise {float(train_cfg.get("step_check_noise") or 0.0):g} σ) '
                     'let no more of them fall than the old policy')
    if train_cfg.get('rollback_unsafe'):
        m = train_cfg.get('rollback_margin')
        slower = (f', or scored more than {float(m):g} m/s above the best kept actor,'
                  if m is not None else '')
        n = int(train_cfg.get('rollback_backtrack') or 0)
        back = (f' (or the first of {n} points 1/2, 1/4, … of the way from it that passed)'
                if n else '')
        k = train_cfg.get('rollback_noise_falls')
        noisy = (f', or, run with its own noise, fell in more than {int(k)} episodes more '
                 'than the last safe actor on the same seeds,' if k is not None else '')
        lines.append('- rollback (outside the paper): an evaluation that fell or broke a limit '
                     f'on its seed or a confirm seed{slower}{noisy} put the last safe actor '
                     f'back{back}')
    return lines


HELDOUT_SEEDS = (1, 2, 3)


def _heldout_results(act, name: str, task: dict, episodes: int, seeds) -> list:
    """(seed, EvalResult) for each held-out seed: the same evaluation on other seeds."""
    from sdac_ros.training.evaluate import evaluate
    return [(s, evaluate(act, robot=name, episodes=episodes, seed=s, task_overrides=task))
            for s in seeds]


def _heldout_table(name: str, results: list) -> list[str]:
    """Card lines: the held-out seeds' table (the trainer picks checkpoints on seed 12345, so
    the headline table alone can flatter a lucky checkpoint)."""
    if not results:
        return []
    from sdac_ros.training.evaluate import result_cells
    names = results[0][1].cost_names
    rows = [f'| {s} | {result_cells(r)} |' for s, r in results]
    return ['## Held-out evaluation seeds', '',
            f'The same evaluation on other seeds (`sdac-eval --robot {name} --seed S`); '
            'the trainer picks checkpoints on seed 12345.', '',
            '| seed | RMS v_x | RMS ω_z | ' + ' | '.join(names) + ' | fall rate | every limit, no fall |',
            '|---|---|---|' + '---|' * len(names) + '---|---|', *rows, '']


def _status(res, heldout: list) -> str:
    """The card's status line: the walking targets on the evaluation seed, and whether the
    held-out seeds keep every limit without a fall."""
    walks = res.safe and res.rms_vx < 0.25
    unsafe = [s for s, r in heldout if not r.safe]
    if walks:
        status = 'meets the walking targets (every limit, no fall, RMS v_x < 0.25 m/s)'
    else:
        status = ('INTERIM: does not meet the walking targets (every limit, no fall, '
                  'RMS v_x < 0.25 m/s); see the table')
    if unsafe:
        status += ('; on held-out seed(s) ' + ', '.join(str(s) for s in unsafe)
                   + ' it falls or breaks a limit')
    elif heldout:
        status += f'; every limit without a fall on all {len(heldout)} held-out seeds'
    return status


def ship(run_dir: Path, out_dir: Path, episodes: int = 20, seed: int = 12345,
         best: bool = False, heldout_seeds=HELDOUT_SEEDS, best_file: Path | None = None) -> Path:
    """Export the run's current actor (or, with `best`, the run's best_policy.safetensors:
    the best evaluation so far that kept every limit without a fall; `best_file` names another
    exported policy of the same run, e.g. a kept snapshot) and write its card, with the
    evaluation table on `seed` and one row per held-out seed."""
    from sdac_ros.agent import SDAC, Policy, checkpoint
    from sdac_ros.training.evaluate import evaluate, format_table

    ckpt = run_dir / 'checkpoint.safetensors'
    agent = SDAC.load(ckpt, device='cpu')
    _, meta = checkpoint.load_file(ckpt)
    trainer = json.loads(meta.get('trainer', '{}'))
    train_cfg = trainer.get('train_config', {})
    robot = train_cfg.get('robot', 'mini_cheetah')
    from sim_bridge.robot import load_robot
    name = load_robot(robot).name
    info = {'robot': name, 'task': train_cfg.get('task', {}), 'preset': train_cfg.get('preset'),
            'sdac_overrides': train_cfg.get('sdac', {}), 'steps': trainer.get('steps'),
            'updates': trainer.get('updates'), 'wall_time_s': trainer.get('elapsed'),
            'seed': train_cfg.get('seed'), 'machine': _machine(),
            'shipped': datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}
    picked = best_file is not None               # a kept policy file named by the caller
    if best and best_file is None:
        best_file = run_dir / 'best_policy.safetensors'
    best = best_file is not None                 # the card names what was shipped
    if best:
        best_file = Path(best_file)
        if not best_file.is_file():
            raise FileNotFoundError(f'{best_file}: no evaluation of this run kept every limit')
        chosen = Policy.from_file(best_file)
        info.update(steps=chosen.info.get('steps', info['steps']), source='best evaluation')
        for h in trainer.get('history', []):
            if h.get('steps') == info['steps']:        # the evaluation that chose it
                info['wall_time_s'] = h.get('time', info['wall_time_s'])
        policy = Policy.from_tensors(chosen.tensors(), info=info)
    else:
        policy = Policy.from_tensors(agent.export_policy(), info=info)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f'{name}.safetensors'
    policy.save(path)
    policy = Policy.from_file(path)                      # evaluate what was written
    res = evaluate(lambda o: policy.act(o, deterministic=True), robot=name, episodes=episodes,
                   seed=seed, task_overrides=info['task'])
    table = format_table(res)
    heldout = _heldout_results(lambda o: policy.act(o, deterministic=True), name, info['task'],
                               episodes, heldout_seeds or ())
    status = _status(res, heldout)
    card = [f'# {name} — SDAC policy', '', f'**Status:** {status}', '',
            f'- file: `{path.name}` (actor + observation normaliser, safetensors)',
            _robot_line(name),
            f'- preset: `{info["preset"]}`, overrides: `{json.dumps(info["sdac_overrides"])}`',
            *_schedule_lines(train_cfg.get('log_std_max_schedule') or {}),
            *_explorer_lines(train_cfg),
            *_safeguard_lines(train_cfg),
            f'- task settings: `{json.dumps(info["task"])}`',
            *_task_lines(info['task']),
            f'- training: {info["steps"]:,d} env steps, '
            f'{(info["wall_time_s"] or 0) / 3600:.2f} h wall time'
            + ((f' (the policy kept at that evaluation, `{best_file.name}`)' if picked
                else ' (best evaluation of the run)') if best
               else f', {info["updates"]} updates'),
            *_lineage_lines(trainer),
            f'- machine: {info["machine"]}', f'- seed: {info["seed"]}',
            f'- shipped: {info["shipped"]}', '',
            f'## Evaluation (`sdac-eval --robot {name}`: {episodes} episodes × 500 steps, '
            f'seed {seed})', '', table, '',
            *_heldout_table(name, heldout)]
    (out_dir / f'{name}.md').write_text('\n'.join(card))
    print('\n'.join(card))
    return path


#: card notes for task settings that differ from the paper's task (README, "Options")
_TASK_NOTES = {
    'use_trajectory_generator': 'reference foot lift of {foot_lift_height} m in phase with the '
                                'gait clock (off in the paper: its q_ref is the standing pose)',
    'attitude_gains': 'levelling term [k_φ, k_φ̇, k_θ, k_θ̇] = {attitude_gains} in the reference '
                      '(a deviation from the paper\'s task: the reference has attitude '
                      'feedback)',
    'ankle_gains': 'ankle term [k_θ, k_θ̇] = {ankle_gains} in the reference (a deviation from '
                   'the paper\'s task: the soles have pitch feedback)',
    'mirror': 'left/right mirroring of observation and action (as in the public code)',
    'reward_scale': 'reward scale {reward_scale} in eq. 20 (a deviation from the paper\'s '
                    'reward: -0.1)',
    'lin_vel_weight': 'tracking weight {lin_vel_weight} on ‖v_xy − v_xy^cmd‖² in eq. 20 (a '
                      'deviation from the paper\'s reward: 1)',
    'ang_vel_weight': 'tracking weight {ang_vel_weight} on (ω_z − ω_z^cmd)² in eq. 20 (a '
                      'deviation from the paper\'s reward: 1)',
    'power_weight': 'power weight {power_weight} on Σ|τ·q̇| in eq. 20 (a deviation from the '
                    'paper\'s reward: 1e-3)',
    'command_focus_fraction': '{command_focus_fraction} of the training episodes draw their '
                              'command from {command_focus_ranges} (training distribution '
                              'only; the evaluation uses the full ranges)',
    'stride_gain': 'command-driven stride g = {stride_gain} in the reference (a deviation from '
                   'the paper\'s task)',
    'placement_gains': 'swing-leg placement term [c_d, k_vy, k_φ] = {placement_gains} in the '
                       'reference (a deviation from the paper\'s task)',
    'tilt_cost_ramp_deg': 'graded tilt cost in training, a ramp {tilt_cost_ramp_deg}° wide '
                          'below the threshold (a training surrogate; the evaluation scores '
                          'eq. 20\'s indicator)',
    'push_interval': 'training pushes: every {push_interval} s on average the base\'s '
                     'horizontal velocity changes by U(-{push_velocity}, {push_velocity}) m/s '
                     'per axis (training distribution only; the evaluation never pushes)',
    'command_curriculum_steps': 'command curriculum: the training commands scaled from '
                                '{command_curriculum_start} of the ranges to all of them over '
                                '{command_curriculum_steps} steps (training distribution only; '
                                'the evaluation uses the full ranges)',
    'command_curriculum_fall_target': 'the command curriculum is gated: its scale grows only '
                                      'after a round in which at most '
                                      '{command_curriculum_fall_target} of the episodes fell',
    'assist_gains': 'training assist: a harness torque on the base, [k_p, k_d] = '
                    '{assist_gains}, its scale taken from 1 to 0 over {assist_anneal_steps} '
                    'steps (linear unless gated, below; 0: never removed; training only, the '
                    'evaluation never assists)',
    'assist_fall_target': 'the assist schedule is gated: its scale drops after a round in '
                          'which at most {assist_fall_target} of the episodes fell and rises '
                          'after one with more',
    'assist_deadband_deg': 'the harness is a wall: it acts only past a tilt of '
                           '{assist_deadband_deg}°, and each step past it costs 1 in the '
                           'training tilt cost',
    'assist_torque_max': 'the harness torque is capped at {assist_torque_max} N m',
}


def _task_lines(task: dict) -> list[str]:
    """Card lines naming each task setting that departs from the paper's task."""
    from sdac_ros.task import TaskConfig
    cfg, default = TaskConfig(**task), TaskConfig()
    values = {k: list(v) if isinstance(v, tuple) else v for k, v in vars(cfg).items()}
    return ['  - ' + note.format(**values) for field, note in _TASK_NOTES.items()
            if getattr(cfg, field) != getattr(default, field)]


def _robot_line(name: str) -> str:
    """Card line naming the robot config, and for a variant (`base:`) what it overrides."""
    import yaml

    from sim_bridge.robot import load_robot
    spec = load_robot(name)
    raw = yaml.safe_load(spec.source.read_text()) or {}
    line = (f'- robot: `{name}` (`config/robots/{spec.source.name}`, '
            f'model `{spec.model_path.name}`)')
    if 'base' in raw:
        def value(v):
            same = isinstance(v, list) and v and len(set(map(str, v))) == 1
            return f'{v[0]} for every joint' if same else f'{v}'
        changed = ', '.join(f'{k} = {value(raw[k])}' for k in raw if k != 'base')
        line += f'; a variant of `{Path(str(raw["base"])).stem}` with {changed}'
    return line


@cli_errors('sdac-ship')
def main(argv: list[str] | None = None) -> int:
    from sim_bridge.paths import policies_dir

    p = argparse.ArgumentParser(prog='sdac-ship', description=__doc__.splitlines()[0])
    p.add_argument('run_dir', help='training run folder (holds checkpoint.safetensors)')
    p.add_argument('--out', default=None, help='default: the policies/ folder')
    p.add_argument('--episodes', type=int, default=20)
    p.add_argument('--best', action='store_true',
                   help='ship best_policy.safetensors (best evaluation within every limit)')
    p.add_argument('--policy-file', default=None,
                   help="ship this exported policy of the run instead (e.g. a kept copy of an "
                        "earlier best_policy.safetensors); the run's checkpoint gives the facts")
    p.add_argument('--heldout-seeds', type=int, nargs='*', default=list(HELDOUT_SEEDS),
                   help='also evaluate on these seeds and list them on the card (default 1 2 3)')
    args = p.parse_args(argv)
    ship(Path(args.run_dir), Path(args.out) if args.out else policies_dir(), args.episodes,
         best=args.best, heldout_seeds=args.heldout_seeds,
         best_file=Path(args.policy_file) if args.policy_file else None)
    return 0


if __name__ == '__main__':
    sys.exit(main())
