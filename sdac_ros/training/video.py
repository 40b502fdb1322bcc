"""`sdac-video`: render a policy following a command sequence (forward, turn, backward,
stop) offscreen with MuJoCo and save a small GIF.

Needs an OpenGL backend for offscreen rendering: on a headless Debian machine
`apt-get install libosmesa6` and run with `MUJOCO_GL=osmesa` (the default set here).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


from sdac_ros.training.errors import cli_errors

__all__ = ['COMMAND_SEQUENCE', 'render_policy', 'main']

#: (seconds, v_x m/s, ω_z rad/s): forward, turn, backward, stop
COMMAND_SEQUENCE = ((4.0, 1.0, 0.0), (4.0, 0.5, 0.5), (4.0, -0.6, 0.0), (3.0, 0.0, 0.0))


def render_policy(policy, robot: str, out: Path, width: int = 320, height: int = 240,
                  fps: int = 10, sequence=COMMAND_SEQUENCE, seed: int = 0,
                  task_overrides: dict | None = None) -> Path:
    """Run `policy` on one robot through `sequence` and write an animated GIF to `out`.

    seed: the episode's seed (the reset noise of the standing pose). A robot that falls is
    frozen from then on (as in training and evaluation), so the GIF's last frames repeat; the
    summary line says when it fell."""
    os.environ.setdefault('MUJOCO_GL', 'osmesa')
    import mujoco
    from PIL import Image

    from sdac_ros.task import LocomotionEnv, TaskConfig

    total_steps, fell_at = 0, None
    env = LocomotionEnv(robot=robot, num_envs=1, seed=seed,
                        config=TaskConfig(**(task_overrides or {})).for_evaluation(
                            episode_length=10 ** 6))   # the task as scored: no pushes
    model = env.fleet.model
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height=height, width=width)
    frames = []
    try:
        obs = env.reset(seed=seed)
        control_dt = env.spec.timestep * env.spec.substeps
        every = max(1, int(round(1.0 / (fps * control_dt))))
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, env.spec.base_body)
        cam.distance, cam.elevation, cam.azimuth = 2.0, -20.0, 120.0
        step = 0
        for seconds, vx, wz in sequence:
            n = int(round(seconds / control_dt))
            for _ in range(n):
                env.commands[:] = (vx, 0.0, wz)
                obs[:] = env.observe()                  # observation under the new command
                res = env.step(policy(obs))
                obs = res.obs
                if fell_at is None and res.info['fallen'][0]:
                    fell_at = (step + 1) * control_dt
                if step % every == 0:
                    data.qpos[:] = env.fleet.qpos[0]
                    data.qvel[:] = env.fleet.qvel[0]
                    mujoco.mj_forward(model, data)
                    renderer.update_scene(data, camera=cam)
                    frames.append(Image.fromarray(renderer.render()))
                step += 1
        total_steps = step
    finally:
        renderer.close()
        env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    frames = [f.convert('P', palette=Image.ADAPTIVE, colors=32) for f in frames]
    frames[0].save(out, save_all=True, append_images=frames[1:], loop=0,
                   duration=int(1000 / fps), optimize=True)
    fall = 'no fall' if fell_at is None else f'the robot fell at {fell_at:.2f} s'
    print(f'sdac-video: {len(frames)} frames of {total_steps} control steps (seed {seed}, '
          f'{fall}) -> {out} ({out.stat().st_size / 1e6:.2f} MB)')
    return out


@cli_errors('sdac-video')
def main(argv: list[str] | None = None) -> int:
    from sdac_ros.agent import Policy
    from sim_bridge.paths import policies_dir
    from sim_bridge.robot import load_robot

    p = argparse.ArgumentParser(prog='sdac-video', description=__doc__.splitlines()[0])
    p.add_argument('--robot', default='mini_cheetah')
    p.add_argument('--policy', default=None, help='default: policies/<robot>.safetensors')
    p.add_argument('--out', default=None, help='default: docs/media/<robot>.gif')
    p.add_argument('--width', type=int, default=240)
    p.add_argument('--height', type=int, default=180)
    p.add_argument('--fps', type=int, default=8)
    p.add_argument('--seed', type=int, default=0,
                   help='episode seed (reset noise of the standing pose); default 0')
    args = p.parse_args(argv)
    spec = load_robot(args.robot)
    path = Path(args.policy) if args.policy else policies_dir() / f'{spec.name}.safetensors'
    policy = Policy.from_file(path)
    out = Path(args.out) if args.out else Path('docs/media') / f'{spec.name}.gif'
    render_policy(lambda o: policy.act(o, deterministic=True), spec.name, out,
                  args.width, args.height, args.fps, seed=args.seed,
                  task_overrides=policy.info.get('task', {}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
