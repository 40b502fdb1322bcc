"""Does the policy step's direction do in simulation what the critics predict?

Loads an agent checkpoint, builds the policy step of one update exactly as SDAC.update does
(the linearised problem on `--states` independent replay states, the Fisher products, the
trust-region or gradient-integration direction x), and then, for each multiple t of x,
prints the critics' F_k at ψ₀ + t·x next to a deterministic evaluation of that policy in
MuJoCo (fall rate, RMS v_x, per-step cost rates over two seeds of `--episodes` episodes).
t = 1 is the step the update would take before its line search.

    python bench/probe_recovery_direction.py runs/<run>/checkpoint.safetensors --robot cassie
        [--task foot_lift_height=0.01] [--t 0,1,3,10,30] [--episodes 20]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
import yaml
from torch.nn.utils import vector_to_parameters

from sdac_ros.agent import SDAC
from sdac_ros.agent import trust_region as tr
from sdac_ros.training.evaluate import evaluate


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('checkpoint')
    p.add_argument('--robot', required=True)
    p.add_argument('--task', action='append', default=[], metavar='FIELD=VALUE',
                   help='TaskConfig override of the run (the trajectory generator is on)')
    p.add_argument('--t', default='0,1,3,10,30', help='multiples of the step direction')
    p.add_argument('--states', type=int, default=4000)
    p.add_argument('--episodes', type=int, default=20)
    p.add_argument('--seeds', default='12345,7')
    p.add_argument('--fisher-subsample', type=float, default=None,
                   help="override the run's fisher_subsample (1.0: every state)")
    args = p.parse_args(argv)
    if not Path(args.checkpoint).is_file():
        print(f'probe_recovery_direction: no checkpoint at {args.checkpoint}', file=sys.stderr)
        return 2
    task = {'use_trajectory_generator': True}
    for item in args.task:
        key, sep, value = item.partition('=')
        if not sep:
            print(f'probe_recovery_direction: --task wants FIELD=VALUE, got {item!r}',
                  file=sys.stderr)
            return 2
        task[key] = yaml.safe_load(value)
    ts = [float(x) for x in args.t.split(',')]
    seeds = [int(s) for s in args.seeds.split(',')]
    torch.set_num_threads(1)

    agent = SDAC.load(args.checkpoint, device='cpu')
    cfg = agent.cfg
    if args.fisher_subsample is not None:
        cfg.fisher_subsample = args.fisher_subsample
    for q in agent.critics.parameters():
        q.requires_grad_(False)
    obs_n, action, mu_logp, _ = agent.sample_policy_states(args.states)
    noise = torch.randn(args.states, agent.act_dim, generator=agent._gen)
    sur = agent.policy_surrogates(obs_n, action, mu_logp, noise)
    hvp = tr.fisher_vector_product(agent.actor, obs_n, cfg.cg_damping,
                                   subsample=cfg.fisher_subsample, generator=agent._gen)
    d = np.asarray(cfg.d)
    step = tr.policy_direction(sur.g, sur.B, sur.F0, d, hvp, cfg.trust_region_eps, cfg.zeta,
                               cfg.cg_iters)
    print(f'{args.checkpoint}: step kind {step.kind}, F0 {np.round(sur.F0, 2).tolist()}, '
          f'd {np.round(d, 2).tolist()}, ε {cfg.trust_region_eps}, Fisher on '
          f'{cfg.fisher_subsample:.0%} of the states')
    x = step.direction.detach()
    params = list(agent.actor.parameters())
    print(f'{"t":>5} {"KL":>7}  {"critic F_k":<24} | {"fall":>5} {"RMS v_x":>7}  cost rates')
    for t in ts:
        _, f, kl = sur.evaluate(sur.params0 + t * x)      # leaves the actor at ψ₀ + t·x
        results = [evaluate(lambda o: agent.act(o, deterministic=True)[0], robot=args.robot,
                            seed=s, episodes=args.episodes, task_overrides=task)
                   for s in seeds]
        fall = np.mean([r.fall_rate for r in results])
        rms = np.mean([r.rms_vx for r in results])
        costs = np.mean([r.cost_rates for r in results], axis=0)
        print(f'{t:5.1f} {kl:7.4f}  {str(np.round(f, 2).tolist()):<24} | {fall:5.3f} {rms:7.3f}'
              f'  {np.round(costs, 4).tolist()}', flush=True)
    vector_to_parameters(sur.params0, params)
    return 0


if __name__ == '__main__':
    sys.exit(main())
