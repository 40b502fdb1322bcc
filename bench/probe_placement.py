"""Open-loop balance probe: a recipe's reference (zero policy action) with a foot-placement
feedback on the swing legs, under i.i.d. exploration-like action noise.

Not part of the task: a "what if" probe for a reference term (session 16, for Cassie, whose
trained fleet falls backwards once the pelvis leans past the toes' 45 N m). Open loop the
term cut Cassie's falls 3.5x at σ = 0.025; trained on (docs/runs/cs_pl) it did not help, so
it is not a task option. Per control step, with the stance leg the one whose planned contact
holds (sin φ_i ≤ 0):

    d_x = (CoM − stance foot) · h_x          h_x: the base heading in the ground plane
    v_x = v_base · h_x                        (world frame base velocity)
    Δq[swing joint of each swing leg] = c_d·d_x + c_v·(v_x − v_x^cmd)      (rad)

added to the action (in action units, Δq / (upper − lower)) before the filter, like the
task's ankle term, plus a = σ·ε, ε ~ N(0, I), clipped to [−1, 1]. The table gives, per
(c_d, c_v) and σ, the fraction of robots that fell within --steps control steps, their mean
v_x after the first 100 steps (live robots) and the contact-timing cost rate.

The task settings come from a training recipe (--config, its `task` mapping), with
mirroring off (the feedback is written in the robot's own frame; a zero policy action is the
same reference either way). --swing-joints names one joint per leg (in leg order) that
swings the leg forwards for a positive angle (Cassie: left_hip_pitch,right_hip_pitch).

Usage: python bench/probe_placement.py --config config/train_cassie.yaml
       --swing-joints left_hip_pitch,right_hip_pitch [--gains '0,0;-0.6,0;-0.3,-0.2']
       [--sigmas 0.018,0.025] [--robots 32] [--seeds 1,2,3] [--steps 500] [--command 0]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a source checkout

from sdac_ros.task import LocomotionEnv, TaskConfig  # noqa: E402
from sdac_ros.training.config import TrainConfig  # noqa: E402


def placement_offsets(d_x: np.ndarray, v_x: np.ndarray, v_cmd: np.ndarray,
                      swing: np.ndarray, swing_joint: np.ndarray, gains: tuple[float, float],
                      n_joints: int) -> np.ndarray:
    """Joint offsets (N, n_joints), rad: c_d·d_x + c_v·(v_x − v_cmd) on the swing joint of
    every swing leg (swing (N, n_legs) bool; swing_joint (n_legs,) joint indices)."""
    c_d, c_v = gains
    out = np.zeros((d_x.shape[0], n_joints))
    u = c_d * d_x + c_v * (v_x - v_cmd)                     # (N,)
    for leg, j in enumerate(swing_joint):
        out[:, j] += np.where(swing[:, leg], u, 0.0)
    return out


def heading_terms(env: LocomotionEnv, data: mujoco.MjData, site_ids: list[int]):
    """d_x (N,), v_x (N,) and the swing mask (N, n_legs) of the env's current state."""
    qpos, qvel = env.fleet.qpos, env.fleet.qvel
    com = env.com.from_qpos(qpos)                           # (N, 3) world, m
    w, x, y, z = qpos[:, 3:7].T
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    h = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)        # heading in the ground plane
    n = qpos.shape[0]
    feet = np.empty((n, len(site_ids), 2))
    for i in range(n):                                      # foot sites, world frame
        data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(env.fleet.model, data)
        feet[i] = data.site_xpos[site_ids, :2]
    stance = np.sin(env.controller.phases(env.fleet.time)) <= 0.0   # planned contact
    # the stance foot: the first leg in planned contact (the walk has one at a time)
    st = np.argmax(stance, axis=1)
    d_x = np.sum((com[:, :2] - feet[np.arange(n), st]) * h, axis=1)
    v_x = np.sum(qvel[:, 0:2] * h, axis=1)
    return d_x, v_x, ~stance


def run(task: dict, robot: str, swing_joints: list[str], gains: tuple[float, float],
        sigma: float, robots: int, seed: int, steps: int, command: float) -> dict:
    cfg = TaskConfig(**{**task, 'mirror': False, 'episode_length': steps,
                        'resample_commands': False, 'command_focus_fraction': 0.0})
    env = LocomotionEnv(robot, num_envs=robots, config=cfg, seed=seed)
    try:
        spec, model = env.spec, env.fleet.model
        if len(swing_joints) != len(spec.leg_names):
            raise SystemExit(f'--swing-joints: one joint per leg {spec.leg_names}, '
                             f'got {swing_joints}')
        unknown = [j for j in swing_joints if j not in spec.joint_names]
        if unknown:
            raise SystemExit(f'--swing-joints: {unknown} are not joints of {spec.name} '
                             f'({spec.joint_names})')
        swing_joint = np.array([spec.joint_names.index(j) for j in swing_joints])
        site_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s)
                    for s in spec.foot_sites]
        data = mujoco.MjData(model)
        scale = spec.q_upper - spec.q_lower
        rng = np.random.default_rng(seed)
        env.reset(seed=seed)
        cmd = np.zeros((robots, 3))
        cmd[:, 0] = command
        env.set_commands(cmd)
        env.observe()
        fell = np.zeros(robots, dtype=bool)
        vx, contact = [], []
        for k in range(steps):
            d_x, v_x, swing = heading_terms(env, data, site_ids)
            dq = placement_offsets(d_x, v_x, cmd[:, 0], swing, swing_joint, gains,
                                   spec.n_joints)
            a = dq / scale + sigma * rng.standard_normal(dq.shape)
            res = env.step(np.clip(a, -1.0, 1.0))
            fell |= res.info['fallen']
            if k >= min(100, steps // 2):
                vx.append(np.where(fell, np.nan, env.last_state.base_lin_vel[:, 0]))
                contact.append(res.costs[:, 2])
    finally:
        env.close()
    live = np.array(vx)
    return {'fell': float(fell.mean()),
            'vx': float(np.nanmean(live)) if np.isfinite(live).any() else float('nan'),
            'contact_timing': float(np.mean(contact))}


def _numbers(text: str, what: str) -> list[float]:
    try:
        return [float(x) for x in text.split(',') if x.strip()]
    except ValueError:
        raise SystemExit(f'{what}: expected comma-separated numbers, got {text!r}') from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--config', required=True, help='training recipe YAML (its robot and task)')
    p.add_argument('--swing-joints', required=True,
                   help='one joint per leg, comma separated, that swings the leg forwards')
    p.add_argument('--gains', default='0,0;-0.6,0;-0.3,-0.2',
                   help="(c_d rad/m, c_v rad s/m) pairs, ';' separated")
    p.add_argument('--sigmas', default='0.018,0.025', help='action noise σ values')
    p.add_argument('--robots', type=int, default=32)
    p.add_argument('--seeds', default='1,2,3')
    p.add_argument('--steps', type=int, default=500)
    p.add_argument('--command', type=float, default=0.0, help='v_x command, m/s')
    args = p.parse_args(argv)
    if args.robots < 1 or args.steps < 2:
        p.error('--robots must be >= 1 and --steps >= 2')
    gains = []
    for pair in args.gains.split(';'):
        g = _numbers(pair, '--gains')
        if len(g) != 2:
            p.error(f'--gains: each pair is c_d,c_v; got {pair!r}')
        gains.append((g[0], g[1]))
    sigmas = _numbers(args.sigmas, '--sigmas')
    if any(s < 0 for s in sigmas):
        p.error('--sigmas must be >= 0')
    seeds = [int(s) for s in _numbers(args.seeds, '--seeds')]
    cfg = TrainConfig.from_yaml(args.config)
    joints = [j.strip() for j in args.swing_joints.split(',') if j.strip()]
    print(f'{args.config}: robot {cfg.robot}, task {cfg.task} (mirror off), '
          f'{args.robots} robots x seeds {seeds}, {args.steps} steps, v_x command '
          f'{args.command:+.2f} m/s')
    print('| c_d | c_v | σ | fell | mean v_x (m/s) | contact timing |')
    print('|---|---|---|---|---|---|')
    for g in gains:
        for s in sigmas:
            rs = [run(cfg.task, cfg.robot, joints, g, s, args.robots, seed, args.steps,
                      args.command) for seed in seeds]
            print(f'| {g[0]:+.2f} | {g[1]:+.2f} | {s:.3f} | {np.mean([r["fell"] for r in rs]):.2f} '
                  f'| {np.nanmean([r["vx"] for r in rs]):+.2f} '
                  f'| {np.mean([r["contact_timing"] for r in rs]):.2f} |', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
