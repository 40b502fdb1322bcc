"""Do the critics' action gradients point where the simulator goes, and does the policy step
follow them?

Two measurements on an agent checkpoint, each in MuJoCo with the run's own task (harness,
reference terms and training surrogates included, so the training fleet's costs are what is
measured), `--robots` robots for `--steps` control steps from a reset, commands drawn from the
training ranges:

1. **Action-space perturbations** of the deterministic policy a₀(s) = tanh μ(s): at every step
   a = clip(a₀ − ε·u(s), −1, 1) with u a unit vector per state, for
   - `none`      u = 0 (the policy itself);
   - `descent`   u = ∇_a F_k(s, a₀)/‖·‖, F_k = mean + σ_α·std of signal k's atoms at s
                 (both critics, every atom), the constraint's risk measure per state;
   - `ascent`    u = −(that);
   - `random`    u a fresh random unit vector each step;
   - `reward`    u = −∇_a mean Q_R(s, a₀)/‖·‖ (ascent of the reward critic).
   The table shows the per-step cost rates and reward. If the critic's action gradient is
   informative, `descent` has a lower cost k than `none`, `random` and `ascent`.
2. **The policy step**: one `SDAC.update` from the checkpoint (its replay, its settings, with
   `--policy-states/--policy-window/--cg-iters/--fisher-subsample/--reach-fraction/
   --policy-frozen/--policy-streams` overrides), then on on-policy states the action change
   Δa(s) = tanh μ'(s) − tanh μ(s) against the per-state descent direction −∇_a F_k: mean
   and median cosine and the share of states where it is positive, and ‖Δa‖; and against
   the reward critics' ascent ∇_a Q_R; also the cosines with every state's vectors stacked
   (a state counts by the size of its gradient) and the first-order change of the per-state
   risk and reward that Δa makes.
   The step is the natural-gradient realisation of the critics' gradients in the actor's
   parameters; a cosine near 0 means it does not move the actions the way the critics ask.
3. With `--units`: per signal, the critics' live hidden units (ReLU > 0) on the policy's own
   states and the share of states where the risk has no action gradient at all (session 38:
   on a Cassie checkpoint the tilt critics had none on 35 % of the states).

Session 25 (docs/sessions/2026-12-16-session25.md): on a walled Cassie checkpoint the tilt
critic's descent cut the tilt cost 0.143 → 0.057 (ascent 0.503) at ε = 0.015, while the
update's own recovery step moved the actions at cosine 0.08 to that direction (0.37 with the
policy states from the newest 8,000 replay steps).

Usage: python bench/probe_action_gradients.py CHECKPOINT RUN_CONFIG [--signal 1] [--eps 0.015]
       [--robots 32] [--steps 300] [--seed 5] [--modes none,descent,ascent,random,reward]
       [--no-step] [--policy-states N] [--policy-window N] [--cg-iters N]
       [--fisher-subsample F] [--reach-fraction R] [--policy-frozen act|drop|fixed]
       [--policy-streams N] [--units]
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a source checkout

from sdac_ros.agent import SDAC  # noqa: E402
from sdac_ros.agent.risk import sigma_alpha  # noqa: E402
from sdac_ros.task import LocomotionEnv, TaskConfig  # noqa: E402

MODES = ('none', 'descent', 'ascent', 'random', 'reward')


def risk_per_state(agent: SDAC, obs_n: torch.Tensor, a: torch.Tensor, signal: int
                   ) -> torch.Tensor:
    """(N,): signal 0 the reward critics' mean; k ≥ 1 mean + σ_α·std over critics × atoms."""
    z = agent.critics(obs_n, a)[signal]                       # (C, N, M)
    mean = z.mean(dim=(0, 2))
    if signal == 0:
        return mean
    return mean + sigma_alpha(agent.cfg.risk_level) * z.std(dim=(0, 2))


def action_gradient(agent: SDAC, obs_n: torch.Tensor, a0: torch.Tensor, signal: int
                    ) -> torch.Tensor:
    """∇_a of risk_per_state at a₀ (N, A)."""
    a = a0.detach().clone().requires_grad_(True)
    (g,) = torch.autograd.grad(risk_per_state(agent, obs_n, a, signal).sum(), a)
    return g


def unit_action_gradient(agent: SDAC, obs_n: torch.Tensor, a0: torch.Tensor, signal: int
                         ) -> torch.Tensor:
    """∇_a of risk_per_state at a₀, normalised per state (N, A)."""
    g = action_gradient(agent, obs_n, a0, signal)
    return g / (g.norm(dim=1, keepdim=True) + 1e-12)


def critic_units(agent: SDAC, obs_n: torch.Tensor, a0: torch.Tensor) -> list[dict]:
    """Per signal: how many of its critics' hidden units are live (> 0) at (s, a₀), and on
    what share of the states its risk has no action gradient at all (every path from a
    through a ReLU is cut: Z(s, ·) is constant there). One dict per signal: 'zero_grad',
    and per hidden layer i 'live_median_i' (median over states and critics of the live
    share) and 'dead_i' (share of (state, critic) pairs with no live unit)."""
    critics = agent.critics
    with torch.no_grad():
        layers = critics.hidden_layers(obs_n, a0)
    out = []
    for k in range(agent.num_signals):
        grad = action_gradient(agent, obs_n, a0, k)
        row = {'zero_grad': float((grad.norm(dim=1) == 0).float().mean())}
        members = slice(k * critics.n_critics, (k + 1) * critics.n_critics)
        for i, x in enumerate(layers):
            live = (x[members] > 0).float().mean(-1)                  # (C, N) live share
            row[f'live_median_{i + 1}'] = float(live.median())
            row[f'dead_{i + 1}'] = float((live == 0).float().mean())
        out.append(row)
    return out


def on_policy_states(agent: SDAC, task: dict, robot: str, n: int, seed: int,
                     steps: int = 100) -> tuple[torch.Tensor, torch.Tensor]:
    """Normalised states of a deterministic rollout of `steps` steps from a reset, n robots,
    and the policy's actions a₀ = tanh μ(s) there."""
    env = _env(task, robot, n, seed)
    try:
        obs, seen = env.reset(seed=seed), []
        for _ in range(steps):
            obs = env.step(agent.act(obs, deterministic=True)[0]).obs
            seen.append(obs.copy())
    finally:
        env.close()
    o = agent.normalizer.normalize(torch.as_tensor(np.concatenate(seen), dtype=torch.float32))
    with torch.no_grad():
        a0 = torch.tanh(agent.actor.dist_params(o)[0])
    return o, a0


def global_cosine(x: torch.Tensor, y: torch.Tensor) -> float:
    """Cosine between x and y stacked over all states (each state weighted by its norms)."""
    return float((x * y).sum() / (x.norm() * y.norm() + 1e-30))


def row_cosines(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """(N,) cosine between the rows of x and y (0 where either row is 0)."""
    nx, ny = x.norm(dim=1), y.norm(dim=1)
    return torch.where((nx > 0) & (ny > 0), (x * y).sum(1) / (nx * ny + 1e-30),
                       torch.zeros_like(nx))


def _env(task: dict, robot: str, n: int, seed: int) -> LocomotionEnv:
    return LocomotionEnv(robot, num_envs=n, config=TaskConfig(**task), seed=seed)


def perturbed_rollout(agent: SDAC, task: dict, robot: str, mode: str, eps: float,
                      signal: int, n: int, steps: int, seed: int) -> tuple[np.ndarray, float]:
    """Mean per-step costs (K,) and reward of the deterministic policy perturbed by `mode`."""
    if mode not in MODES:
        raise ValueError(f'mode must be one of {MODES}, got {mode!r}')
    env = _env(task, robot, n, seed)
    gen = torch.Generator().manual_seed(seed)
    try:
        obs = env.reset(seed=seed)
        costs, reward = np.zeros(env.num_costs), 0.0
        for _ in range(steps):
            o = agent.normalizer.normalize(torch.as_tensor(obs, dtype=torch.float32))
            with torch.no_grad():
                a0 = torch.tanh(agent.actor.dist_params(o)[0])
            if mode == 'none':
                u = torch.zeros_like(a0)
            elif mode == 'random':
                u = torch.randn(a0.shape, generator=gen)
                u = u / u.norm(dim=1, keepdim=True)
            elif mode == 'reward':
                u = -unit_action_gradient(agent, o, a0, 0)
            else:
                u = unit_action_gradient(agent, o, a0, signal)
                u = u if mode == 'descent' else -u
            res = env.step((a0 - eps * u).clamp(-1.0, 1.0).numpy())
            obs = res.obs
            costs += res.costs.mean(0)
            reward += float(res.reward.mean())
    finally:
        env.close()
    return costs / steps, reward / steps


def step_alignment(agent: SDAC, task: dict, robot: str, signal: int, n: int, seed: int,
                   states_steps: int = 100) -> dict[str, float]:
    """One update from the checkpoint; Δa of its step against −∇_a F_k on on-policy states
    (the states of a deterministic rollout of `states_steps` steps from a reset)."""
    o, a0 = on_policy_states(agent, task, robot, n, seed, states_steps)
    grad_f = action_gradient(agent, o, a0, signal)
    grad_r = action_gradient(agent, o, a0, 0)                  # the reward critics' ascent
    stats = agent.update()
    with torch.no_grad():
        delta = torch.tanh(agent.actor.dist_params(o)[0]) - a0
    cos = row_cosines(delta, -grad_f)       # against the per-state descent of F
    cos_r = row_cosines(delta, grad_r)      # against the reward critics' ascent
    # first-order change of the summed per-state risk and reward over these states
    d_f, d_r = float((grad_f * delta).sum()), float((grad_r * delta).sum())
    return {'kind': ('recovery' if stats.get('step/recovery') else
                     'trust region' if stats.get('step/trust_region') else 'none'),
            'kl': stats.get('kl', float('nan')), 'F': stats.get(f'F/{signal - 1}', float('nan')),
            'd': stats.get(f'd/{signal - 1}', float('nan')),
            'delta_norm': float(delta.norm(dim=1).mean()), 'cos_mean': float(cos.mean()),
            'cos_median': float(cos.median()), 'cos_positive': float((cos > 0).float().mean()),
            'cos_reward_mean': float(cos_r.mean()),
            'cos_reward_positive': float((cos_r > 0).float().mean()),
            'cos_global': global_cosine(delta, -grad_f), 'cos_reward_global':
            global_cosine(delta, grad_r), 'dF_first_order': d_f / len(o),
            'dQ_first_order': d_r / len(o)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('checkpoint')
    p.add_argument('config', help='the run\'s YAML (sdac-train --config): robot and task')
    p.add_argument('--signal', type=int, default=1, help='cost signal k (1 = tilt)')
    p.add_argument('--eps', type=float, default=0.015, help='perturbation norm per step')
    p.add_argument('--robots', type=int, default=32)
    p.add_argument('--steps', type=int, default=300)
    p.add_argument('--seed', type=int, default=5)
    p.add_argument('--modes', default=','.join(MODES))
    p.add_argument('--no-step', action='store_true', help='skip the policy-step measurement')
    p.add_argument('--units', action='store_true',
                   help="also the critics' live hidden units and zero action gradients on "
                        "the policy's own states")
    p.add_argument('--policy-states', type=int, default=None)
    p.add_argument('--policy-window', type=int, default=None)
    p.add_argument('--cg-iters', type=int, default=None)
    p.add_argument('--fisher-subsample', type=float, default=None)
    p.add_argument('--reach-fraction', type=float, default=None)
    p.add_argument('--policy-frozen', choices=('act', 'drop', 'fixed'), default=None)
    p.add_argument('--policy-streams', type=int, default=None,
                   help="the policy step on the replay's first N streams only (a run with "
                        "explorers: num_envs - explorers; TrainConfig.explorer_states drop)")
    args = p.parse_args(argv)
    from sdac_ros.training import TrainConfig
    run = TrainConfig.from_yaml(args.config)
    task = dict(run.task, episode_length=10 ** 6)       # no resets inside the rollout
    agent = SDAC.load(args.checkpoint, device='cpu')
    if not 1 <= args.signal <= agent.num_costs:
        p.error(f'--signal must be a cost index in 1..{agent.num_costs}')
    print(f'{args.checkpoint}: {run.robot}, {args.robots} robots x {args.steps} steps, '
          f'eps {args.eps}, signal {args.signal}')
    for mode in filter(None, args.modes.split(',')):    # --modes '': no perturbed rollout
        c, r = perturbed_rollout(agent, task, run.robot, mode.strip(), args.eps, args.signal,
                                 args.robots, args.steps, args.seed)
        print(f'  {mode:8s} costs {np.array2string(c, precision=4)}  reward/step {r:.4f}',
              flush=True)
    if args.units:
        o, a0 = on_policy_states(agent, task, run.robot, args.robots, args.seed)
        names = ['reward'] + [f'cost {k}' for k in range(1, agent.num_signals)]
        for name, row in zip(names, critic_units(agent, o, a0)):
            layers = ', '.join(f"layer {key[-1]}: median live {row[key]:.1%}, no live unit on "
                               f"{row['dead_' + key[-1]]:.0%}" for key in row
                               if key.startswith('live_median_'))
            print(f"  critics of {name}: no action gradient on {row['zero_grad']:.0%} of "
                  f"{len(o)} on-policy states; {layers}", flush=True)
    if not args.no_step:
        over = {k: v for k, v in (('policy_states', args.policy_states),
                                  ('policy_window', args.policy_window),
                                  ('cg_iters', args.cg_iters),
                                  ('fisher_subsample', args.fisher_subsample),
                                  ('reach_fraction', args.reach_fraction),
                                  ('policy_frozen', args.policy_frozen)) if v is not None}
        if over:
            agent.cfg = dataclasses.replace(agent.cfg, **over)
        if args.policy_streams is not None:
            agent.set_policy_streams(range(args.policy_streams))
            over['policy_streams'] = args.policy_streams
        s = step_alignment(agent, task, run.robot, args.signal, args.robots, args.seed)
        print(f"  policy step ({s['kind']}, KL {s['kl']:.4f}, F {s['F']:.3g} / d {s['d']:.3g}"
              f"{', ' + str(over) if over else ''}): |Δa| {s['delta_norm']:.2e}, "
              f"cos(Δa, −∇_a F) mean {s['cos_mean']:.3f} median {s['cos_median']:.3f}, "
              f"positive on {s['cos_positive']:.0%} of the states; "
              f"cos(Δa, ∇_a Q_R) mean {s['cos_reward_mean']:.3f}, positive on "
              f"{s['cos_reward_positive']:.0%}; stacked over the states (weighted by the "
              f"gradients' size) cos {s['cos_global']:.3f} / {s['cos_reward_global']:.3f}; "
              f"first-order change per state of the risk {s['dF_first_order']:+.2e}, of Q_R "
              f"{s['dQ_first_order']:+.2e}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
