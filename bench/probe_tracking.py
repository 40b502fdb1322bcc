"""Tracking probe: where does a policy's RMS v_x come from, and is the reward what limits it?

Not a speed benchmark. It runs `sdac-eval`'s episodes (20 × 500 steps, seed 12345,
commands from the robot's full ranges, deterministic actions) and prints two tables.

1. The RMS of v_x − v_x^cmd split by time: the start-up (t < 50 control steps, the first
   second from standing) and the rest, and the share of the squared error in the start-up;
   then one row per episode, sorted by command, with its mean v_x after t ≥ 100.
2. Scaled commands: the policy is shown v_x^cmd·s instead of v_x^cmd (s ∈ --scales), and
   the run is scored against the true command: eq. 20's return R = Σ_t r(s_t, v^cmd) and the
   RMS v_x. If a policy made to go faster (s > 1) tracks better but earns less true return,
   the policy is where the reward wants it: the power term 1e-3·Σ|τ·q̇| costs more than the
   tracking gains, and training on that reward will not bring the RMS down further (a
   reward-limited policy). If the true return rises with s, the policy is short of the
   reward's optimum (learning-limited).

Usage: python bench/probe_tracking.py POLICY [--scales 1,1.1,1.2] [--seed 12345]
       [--episodes 20] [--steps 500]
"""
from __future__ import annotations

import argparse

import numpy as np

from sdac_ros.agent import Policy
from sdac_ros.task import LocomotionEnv, TaskConfig, reward
from sim_bridge.robot import load_policy_robot

STARTUP = 50      # control steps counted as the start-up from standing (1 s at 50 Hz)


def run(policy: Policy, seed: int, scale: float = 1.0, episodes: int = 20,
        steps: int = 500) -> dict:
    """sdac-eval's episodes with the policy shown v_x^cmd·scale; scored on the true command.
    At scale 1 the return and RMS are sdac-eval's (same environment, seed and actions)."""
    cfg = TaskConfig(**policy.info.get('task', {})).for_evaluation(episode_length=steps)
    env = LocomotionEnv(load_policy_robot(policy.info), num_envs=episodes, config=cfg,
                        seed=seed)
    try:
        env.reset(seed=seed)
        true = env.commands.copy()                  # (N, 3): the evaluation's commands
        shown = true.copy()
        shown[:, 0] *= scale
        env.set_commands(shown)
        obs = env.observe()
        err = np.full((steps, episodes), np.nan)    # v_x − v_x^cmd before a fall
        vx = np.zeros((steps, episodes))
        ret = np.zeros(episodes)
        fallen = np.zeros(episodes, dtype=bool)
        for t in range(steps):
            res = env.step(policy.act(obs, deterministic=True))
            obs = res.obs
            state = env.last_state                  # frozen after a fall: its reward repeats
            ret += reward(state, true, cfg)
            fallen |= res.info['fallen']
            vx[t] = state.base_lin_vel[:, 0]
            err[t] = np.where(fallen, np.nan, vx[t] - true[:, 0])
        return {'cmd': true, 'vx': vx, 'err': err, 'ret': ret, 'fallen': fallen}
    finally:
        env.close()


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(x ** 2)))


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('policy')
    p.add_argument('--scales', default='1,1.1,1.2',
                   help='comma-separated factors on the v_x command shown to the policy')
    p.add_argument('--seed', type=int, default=12345)
    p.add_argument('--episodes', type=int, default=20)
    p.add_argument('--steps', type=int, default=500)
    args = p.parse_args(argv)
    if args.episodes < 1 or args.steps <= 100:
        p.error('--episodes must be >= 1 and --steps > 100 (the table averages t >= 100)')
    try:
        scales = [float(s) for s in args.scales.split(',')]
    except ValueError:
        scales = []
    if not scales or any(not np.isfinite(s) or s <= 0 for s in scales):
        p.error(f'--scales must be positive numbers, got {args.scales!r}')
    policy = Policy.from_file(args.policy)

    r = run(policy, args.seed, 1.0, args.episodes, args.steps)
    e = r['err']
    share = np.nansum(e[:STARTUP] ** 2) / max(np.nansum(e ** 2), 1e-12)
    print(f'[{policy.info["robot"]}] {args.policy}, seed {args.seed}: RMS v_x {_rms(e):.3f} = '
          f'start-up (t < {STARTUP}) {_rms(e[:STARTUP]):.3f} and after {_rms(e[STARTUP:]):.3f}; '
          f'the start-up holds {share:.0%} of the squared error')
    print('   cmd v_x  cmd ω_z   v_x (t ≥ 100)   RMS t < 50   RMS t ≥ 100   share   fell')
    total = max(np.nansum(e ** 2), 1e-12)
    for i in np.argsort(r['cmd'][:, 0]):
        print(f'   {r["cmd"][i, 0]:+6.2f}   {r["cmd"][i, 2]:+6.2f}   {r["vx"][100:, i].mean():+12.2f}'
              f'   {_rms(e[:STARTUP, i]):10.2f}   {_rms(e[100:, i]):11.2f}   '
              f'{np.nansum(e[:, i] ** 2) / total:5.0%}   {"yes" if r["fallen"][i] else "no"}')

    print('\nscaled v_x commands, scored on the true command (eq. 20 return, mean over episodes):')
    print('   s      return   RMS v_x   falls')
    for s in scales:
        q = r if s == 1.0 else run(policy, args.seed, s, args.episodes, args.steps)
        print(f'   {s:4.2f}  {q["ret"].mean():8.2f}   {_rms(q["err"]):7.3f}   '
              f'{int(q["fallen"].sum())}/{args.episodes}')


if __name__ == '__main__':
    main()
