"""`sdac-train`: train SDAC on a robot from the command line (what train_node does
with `collector: local`, without ROS)."""
from __future__ import annotations

import argparse
import logging
import sys

from sim_bridge.paths import config_dir

from sdac_ros.training.errors import cli_errors

__all__ = ['main']


def parse_assignments(items: list[str], flag: str) -> dict:
    """['a=1', 'b=true'] → {'a': 1, 'b': True} (values parsed as YAML)."""
    import yaml

    out = {}
    for item in items:
        key, sep, value = item.partition('=')
        if not sep or not key:
            raise SystemExit(f'{flag} expects KEY=VALUE, got {item!r}')
        out[key.strip()] = yaml.safe_load(value)
    return out


@cli_errors('sdac-train')
def main(argv: list[str] | None = None) -> int:
    from sdac_ros.training import TrainConfig, Trainer, format_progress

    p = argparse.ArgumentParser(prog='sdac-train', description=__doc__.splitlines()[0])
    p.add_argument('--config', default=str(config_dir() / 'train.yaml'),
                   help='training YAML (default: config/train.yaml)')
    p.add_argument('--robot'), p.add_argument('--preset', choices=['fast', 'paper'])
    p.add_argument('--run-dir', dest='run_dir'), p.add_argument('--seed', type=int)
    p.add_argument('--total-steps', dest='total_steps', type=int)
    p.add_argument('--num-envs', dest='num_envs', type=int)
    p.add_argument('--num-threads', dest='num_threads', type=int,
                   help='MuJoCo rollout threads and torch threads (1 per run when two runs '
                        'share a 2-core machine)')
    p.add_argument('--device'), p.add_argument('--eval-every', dest='eval_every', type=int)
    p.add_argument('--no-resume', dest='resume', action='store_false', default=None)
    p.add_argument('--init-from', dest='init_from', metavar='CHECKPOINT',
                   help='warm start a new run_dir from another run\'s checkpoint (or run '
                        'folder) with this run\'s settings')
    p.add_argument('--init-policy', dest='init_policy', metavar='POLICY',
                   help='warm start a new run_dir\'s actor and normaliser from a policy file '
                        '(critics fresh; see --critic-warmup-updates)')
    p.add_argument('--critic-warmup-updates', dest='critic_warmup_updates', type=int,
                   help='the first N updates train the critics only')
    p.add_argument('--task', dest='task_set', action='append', default=[], metavar='KEY=VALUE',
                   help='override a TaskConfig field (YAML value), e.g. '
                        'use_trajectory_generator=true; repeatable')
    p.add_argument('--sdac', dest='sdac_set', action='append', default=[], metavar='KEY=VALUE',
                   help='override an SDACConfig field of the preset, e.g. critic_epochs=5')
    args = vars(p.parse_args(argv))
    path = args.pop('config')
    task_set, sdac_set = args.pop('task_set'), args.pop('sdac_set')
    if args.get('robot') and not args.get('run_dir'):
        args['run_dir'] = f"runs/{args['robot']}"
    logging.basicConfig(level=logging.INFO, format='%(levelname)s %(name)s: %(message)s')
    cfg = TrainConfig.from_yaml(path, **args)
    cfg.task.update(parse_assignments(task_set, '--task'))
    cfg.sdac.update(parse_assignments(sdac_set, '--sdac'))
    trainer = Trainer(cfg)
    print(f'sdac-train: {cfg.robot}, preset {cfg.preset}, {cfg.num_envs} envs, '
          f'{cfg.total_steps:,d} steps -> {cfg.run_dir} (resumed at {trainer.steps:,d})',
          flush=True)
    try:
        for row in trainer.iterate():
            print(format_progress(row), flush=True)
    except KeyboardInterrupt:
        print('interrupted: the last checkpoint (episode boundary) is kept; rerun to resume')
        return 130
    finally:
        trainer.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
