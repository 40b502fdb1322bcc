"""LocomotionEnv on the real sim_bridge Fleet: smoke, standing, falls, determinism, bad input."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sdac_ros.envs.base import VecEnv
from sdac_ros.task import LocomotionEnv, TaskConfig, tilt_cos
from sim_bridge.robot import known_robots

ROBOTS = known_robots()


def random_actions(rng: np.random.Generator, env: LocomotionEnv) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, (env.num_envs, env.act_dim))


@pytest.mark.parametrize('robot', ROBOTS)
def test_smoke(robot):
    env = LocomotionEnv(robot, num_envs=2, seed=0)
    assert isinstance(env, VecEnv)
    assert env.num_costs == 3
    assert env.cost_names == ('tilt', 'com_height', 'contact_timing')
    assert env.cost_limits == (0.025, 0.025, 0.4)
    n, L = env.spec.n_joints, env.spec.n_legs
    assert env.act_dim == n
    assert env.obs_dim == 15 + 2 * n + 2 * L + 6 * n
    if n == 12 and L == 4:
        assert env.obs_dim == 119
    if n == 10 and L == 2:
        assert env.obs_dim == 99
    obs = env.reset(seed=1)
    assert obs.shape == (2, env.obs_dim) and obs.dtype == np.float32
    rng = np.random.default_rng(0)
    for _ in range(20):
        res = env.step(random_actions(rng, env))
        assert res.obs.shape == res.final_obs.shape == (2, env.obs_dim)
        assert res.reward.shape == (2,) and res.costs.shape == (2, 3)
        for arr in (res.obs, res.final_obs, res.reward, res.costs):
            assert np.all(np.isfinite(arr))
        assert res.terminated.dtype == bool and not res.terminated.any()
        assert res.info['fallen'].shape == res.info['unstable'].shape == (2,)
        assert np.all((res.costs >= 0) & (res.costs <= 1))
        assert np.all(res.reward <= 0)
    env.close()


@pytest.mark.parametrize('robot', ROBOTS)
def test_standing_robot_is_safe(robot):
    """Zero actions hold q_ref: upright (C1 = 0) and tall (C2 = 0); standing still C3 ≈ 0.5."""
    env = LocomotionEnv(robot, num_envs=2, seed=0)
    zero = np.zeros((2, env.act_dim))
    c3 = []
    for _ in range(50):
        res = env.step(zero)
        np.testing.assert_array_equal(res.costs[:, 0], 0.0)
        np.testing.assert_array_equal(res.costs[:, 1], 0.0)
        assert not res.info['fallen'].any()
        c3.append(res.costs[:, 2])
    # every foot on the ground while the clock plans half of them in the air → about 0.5
    assert abs(np.mean(c3) - 0.5) < 0.1


def _knock_over(env: LocomotionEnv, i: int) -> None:
    """Lay robot i on its side (roll 90°) with the base 0.1 m above the ground."""
    qpos, qvel = env.fleet.qpos.copy(), np.zeros_like(env.fleet.qvel)
    qpos[i, 2] = 0.1
    qpos[i, 3:7] = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0]
    env.fleet.set_state(qpos, qvel)


@pytest.mark.parametrize('robot', ROBOTS)
def test_pushed_over_robot_frozen(robot):
    env = LocomotionEnv(robot, num_envs=2, seed=0, config=TaskConfig(episode_length=30))
    zero = np.zeros((2, env.act_dim))
    env.step(zero)
    _knock_over(env, 0)
    res = env.step(zero)
    # robot 0: tilted 90° ≥ 15° and CoM near 0.1 m ≤ b → C1 = C2 = 1; not terminated
    assert res.info['fallen'][0] and not res.info['fallen'][1]
    assert res.costs[0, 0] == 1.0 and res.costs[0, 1] == 1.0
    assert not res.terminated.any() and not res.truncated.any()
    first = (res.obs[0].copy(), res.reward[0], res.costs[0].copy())
    qpos = env.fleet.qpos[0].copy()
    rng = np.random.default_rng(1)
    for k in range(28):   # steps 3 … 30
        res = env.step(random_actions(rng, env))
        # frozen: the same observation, reward and costs repeat
        np.testing.assert_array_equal(res.final_obs[0], first[0])
        assert res.reward[0] == first[1]
        np.testing.assert_array_equal(res.costs[0], first[2])
        assert res.info['fallen'][0]
        if k < 27:   # the robot does not move (until the reset at step 30)
            np.testing.assert_array_equal(env.fleet.qpos[0], qpos)
    # the episode ends at the time limit (30 steps) as truncated, then the robot stands again
    assert res.truncated.all()
    res = env.step(zero)
    assert not res.info['fallen'].any()
    assert res.costs[0, 0] == 0.0


def test_same_seed_same_trajectory():
    robot = ROBOTS[0]
    cfg = TaskConfig(episode_length=15)   # crosses two auto-resets
    runs = []
    for _ in range(2):
        env = LocomotionEnv(robot, num_envs=3, seed=7, config=cfg)
        obs0 = env.reset(seed=11)
        rng = np.random.default_rng(3)
        traj = [obs0]
        for _ in range(35):
            res = env.step(random_actions(rng, env))
            traj += [res.obs, res.final_obs, res.reward, res.costs, res.truncated,
                     env.commands.copy()]
        runs.append(traj)
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)
    # a different seed gives different commands
    env = LocomotionEnv(robot, num_envs=3, seed=7, config=cfg)
    env.reset(seed=12)
    assert not np.array_equal(env.commands, runs[0][6])


def test_truncation_and_commands():
    robot = ROBOTS[0]
    env = LocomotionEnv(robot, num_envs=4, seed=0, config=TaskConfig(episode_length=5))
    lo = [env.spec.command_ranges[k][0] for k in ('vx', 'vy', 'wz')]
    hi = [env.spec.command_ranges[k][1] for k in ('vx', 'vy', 'wz')]
    cmd0 = env.commands.copy()
    assert np.all((cmd0 >= lo) & (cmd0 <= hi))
    zero = np.zeros((4, env.act_dim))
    for k in range(5):
        res = env.step(zero)
        assert res.truncated.all() == (k == 4)
    # at the cut: final_obs is the last observation of the old episode (old command),
    # obs the first of the new one (new command, zero history)
    lay = env.controller.layout
    np.testing.assert_allclose(res.final_obs[:, lay['command_lin_vel']][:, :2], cmd0[:, :2],
                               rtol=1e-6)
    np.testing.assert_allclose(res.obs[:, lay['command_lin_vel']][:, :2], env.commands[:, :2],
                               rtol=1e-6)
    assert not np.array_equal(env.commands, cmd0)
    assert not res.obs[:, lay['hist_joint_err'].start:].any()
    assert res.final_obs[:, lay['hist_joint_target'].start:].any()
    # fixed commands when resampling is off
    env = LocomotionEnv(robot, num_envs=2, seed=0,
                        config=TaskConfig(resample_commands=False, fixed_command=(0.5, 0, 0.1)))
    np.testing.assert_array_equal(env.commands, [[0.5, 0, 0.1]] * 2)


def test_bad_actions_raise():
    env = LocomotionEnv(ROBOTS[0], num_envs=2, seed=0)
    n = env.act_dim
    with pytest.raises(ValueError, match='shape'):
        env.step(np.zeros((2, n + 1)))
    with pytest.raises(ValueError, match='shape'):
        env.step(np.zeros(n))
    bad = np.zeros((2, n))
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match='NaN'):
        env.step(bad)
    bad[1, 3] = np.inf
    with pytest.raises(ValueError, match='inf'):
        env.step(bad)
    with pytest.raises(ValueError):
        LocomotionEnv(ROBOTS[0], num_envs=0)
    with pytest.raises(KeyError):
        LocomotionEnv('no_such_robot')


def test_unstable_env_flagged_and_cut():
    env = LocomotionEnv(ROBOTS[0], num_envs=2, seed=0)
    zero = np.zeros((2, env.act_dim))
    prev = env.step(zero)
    qpos, qvel = env.fleet.qpos.copy(), env.fleet.qvel.copy()
    qvel[1] = 1e300           # overflows to inf/NaN during the next physics step
    env.fleet.set_state(qpos, qvel)
    res = env.step(zero)
    if not res.info['unstable'][1]:
        pytest.skip('the simulator absorbed the huge velocity without a NaN')
    assert res.truncated[1] and not res.terminated[1]
    # the last finite observation / reward / costs stand in for the garbage step
    np.testing.assert_array_equal(res.final_obs[1], prev.obs[1])
    assert res.reward[1] == prev.reward[1]
    np.testing.assert_array_equal(res.costs[1], prev.costs[1])
    for arr in (res.obs, res.final_obs, res.reward, res.costs):
        assert np.all(np.isfinite(arr))
    assert not res.info['unstable'][0] and not res.truncated[0]
    res = env.step(zero)   # the new episode runs normally
    assert np.all(np.isfinite(res.obs)) and not res.info['unstable'].any()


def test_threads_do_not_change_the_trajectory():
    runs = []
    for threads in (1, 2):
        env = LocomotionEnv(ROBOTS[0], num_envs=4, seed=3, num_threads=threads)
        rng = np.random.default_rng(0)
        runs.append([env.step(random_actions(rng, env)).obs for _ in range(10)])
        env.close()
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)


def test_observation_noise_switch():
    clean = LocomotionEnv(ROBOTS[0], num_envs=2, seed=0)
    noisy = LocomotionEnv(ROBOTS[0], num_envs=2, seed=0,
                          config=TaskConfig(observation_noise_std=0.01))
    zero = np.zeros((2, clean.act_dim))
    diff = noisy.step(zero).obs - clean.step(zero).obs
    # noise on every entry, of about the requested size; the clean env is noise-free
    assert np.all(diff != 0) and 0.002 < diff.std() < 0.05


def test_last_state_and_observe():
    env = LocomotionEnv(ROBOTS[0], num_envs=2, seed=0, config=TaskConfig(episode_length=3))
    zero = np.zeros((2, env.act_dim))
    for _ in range(3):
        res = env.step(zero)
    # last_state is s' of the last step, before the auto-reset at the time limit
    assert res.truncated.all()
    lay = env.controller.layout
    np.testing.assert_allclose(res.final_obs[:, lay['joint_pos']],
                               env.last_state.joint_pos, rtol=1e-6)
    # observe(): the current observation; a new command shows up in its command slots only
    obs = env.observe()
    np.testing.assert_array_equal(obs, res.obs)
    env.commands[:] = (0.7, 0.0, -0.2)
    obs2 = env.observe()
    np.testing.assert_allclose(obs2[:, lay['command_lin_vel']], [[0.7, 0, 0]] * 2, rtol=1e-6)
    np.testing.assert_allclose(obs2[:, lay['command_ang_vel']], [[0, 0, -0.2]] * 2, rtol=1e-6)
    rest = np.ones(env.obs_dim, bool)
    rest[:6] = False
    np.testing.assert_array_equal(obs2[:, rest], obs[:, rest])


def test_command_focus_draws_a_fraction_from_the_sub_range():
    """command_focus_fraction of the episodes take v_x from the focused sub-range; the rest
    and the other commands stay uniform in the robot's full ranges; off = the old draws."""
    robot = ROBOTS[0]
    spec_lo = LocomotionEnv(robot, num_envs=1, seed=0).spec.command_ranges['vx']
    n, frac, (flo, fhi) = 4000, 0.5, (0.1, 0.6)
    cfg = TaskConfig(command_focus_fraction=frac, command_focus_ranges={'vx': [flo, fhi]})
    env = LocomotionEnv(robot, num_envs=n, seed=3, config=cfg)
    vx = env.commands[:, 0]
    assert np.all((vx >= spec_lo[0]) & (vx <= spec_lo[1]))
    inside = np.mean((vx >= flo) & (vx <= fhi))
    width = (fhi - flo) / (spec_lo[1] - spec_lo[0])
    expected = frac + (1 - frac) * width                 # focused + uniform ones that land there
    assert abs(inside - expected) < 4 * math.sqrt(expected * (1 - expected) / n)
    # ω_z is still uniform over the whole range (not narrowed for the focused episodes)
    wz_lo, wz_hi = env.spec.command_ranges['wz']
    assert env.commands[:, 2].min() < wz_lo + 0.05 and env.commands[:, 2].max() > wz_hi - 0.05
    # fraction 0 (the default) draws exactly what it drew before the option existed
    a = LocomotionEnv(robot, num_envs=8, seed=1, config=TaskConfig()).commands
    b = LocomotionEnv(robot, num_envs=8, seed=1, config=TaskConfig(
        command_focus_ranges={'vx': [flo, fhi]})).commands
    np.testing.assert_array_equal(a, b)


def test_command_focus_bad_settings_raise():
    with pytest.raises(ValueError, match='needs command_focus_ranges'):
        TaskConfig(command_focus_fraction=0.3)
    with pytest.raises(ValueError, match=r'in \[0, 1\]'):
        TaskConfig(command_focus_fraction=1.5, command_focus_ranges={'vx': [0, 1]})
    with pytest.raises(ValueError, match='unknown command'):
        TaskConfig(command_focus_ranges={'vz': [0, 1]})
    with pytest.raises(ValueError, match='lo <= hi'):
        TaskConfig(command_focus_ranges={'vx': [1, 0]})
    with pytest.raises(ValueError, match='not inside'):
        LocomotionEnv(ROBOTS[0], num_envs=2, seed=0, config=TaskConfig(
            command_focus_fraction=0.5, command_focus_ranges={'vx': [0, 30]}))


def test_pushes_hit_standing_robots_at_the_set_rate():
    """push_interval T: a standing robot is pushed with probability Δt/T per control step;
    a push changes only its base's horizontal world velocity, by at most push_velocity per
    axis; fallen robots are never pushed."""
    cfg = TaskConfig(push_interval=0.1, push_velocity=0.4)     # Δt = 0.02 s: p = 0.2
    env = LocomotionEnv(ROBOTS[0], num_envs=400, seed=3, config=cfg)
    try:
        env.reset(seed=3)
        env.fleet.fallen[:100] = True
        before = env.fleet.qvel.copy()
        env._push()
        dv = env.fleet.qvel - before
    finally:
        env.close()
    hit = np.any(dv != 0.0, axis=1)
    assert not hit[:100].any()                                 # fallen: never pushed
    assert 0.13 < hit[100:].mean() < 0.27                      # 300 robots at p = 0.2
    assert np.all(dv[:, 2:] == 0.0)                            # v_z and every other dof
    assert np.all(np.abs(dv[:, :2]) <= 0.4)
    assert np.abs(dv[hit, :2]).max() > 0.3                     # uniform on [−0.4, 0.4]


def test_pushes_move_the_robot_and_are_seeded():
    cfg = TaskConfig(episode_length=40, push_interval=0.2, push_velocity=0.5)

    def run(config):
        env = LocomotionEnv(ROBOTS[0], num_envs=4, seed=5, config=config)
        try:
            env.reset(seed=5)
            return np.array([env.step(np.zeros((4, env.act_dim))).obs for _ in range(30)])
        finally:
            env.close()

    pushed = run(cfg)
    np.testing.assert_array_equal(pushed, run(cfg))            # same seed, same pushes
    plain = run(TaskConfig(episode_length=40))
    assert not np.allclose(pushed, plain)


def test_evaluation_never_pushes():
    """A policy trained with pushes is evaluated without them (evaluate forces them off)."""
    from sdac_ros.training.evaluate import evaluate

    act = lambda o: np.zeros((o.shape[0], 12))  # noqa: E731
    push = {'push_interval': 0.05, 'push_velocity': 1.0}
    res = evaluate(act, robot='mini_cheetah', episodes=2, steps=40, seed=1, task_overrides=push)
    plain = evaluate(act, robot='mini_cheetah', episodes=2, steps=40, seed=1)
    assert res.rms_vx == plain.rms_vx and res.cost_rates == plain.cost_rates


def test_push_bad_settings_raise():
    with pytest.raises(ValueError, match='push_interval'):
        TaskConfig(push_interval=-1.0, push_velocity=0.1)
    with pytest.raises(ValueError, match='push_velocity'):
        TaskConfig(push_interval=1.0, push_velocity=float('nan'))
    with pytest.raises(ValueError, match='both'):
        TaskConfig(push_interval=1.0)
    with pytest.raises(ValueError, match='both'):
        TaskConfig(push_velocity=0.2)


def test_for_evaluation_turns_the_training_only_choices_off():
    cfg = TaskConfig(push_interval=2.0, push_velocity=0.2, tilt_cost_ramp_deg=5.0,
                     command_focus_fraction=0.5, command_focus_ranges={'vx': [0, 1]},
                     foot_lift_height=0.02)
    ev = cfg.for_evaluation(episode_length=77)
    assert (ev.push_interval, ev.push_velocity, ev.tilt_cost_ramp_deg,
            ev.command_focus_fraction) == (0.0, 0.0, 0.0, 0.0)
    assert ev.episode_length == 77 and ev.foot_lift_height == 0.02    # the task itself kept
    assert set(TaskConfig.TRAINING_ONLY) <= set(TaskConfig().__dict__)


def _tilted(env, i, axis, deg):
    """Robot i's base turned by `deg` about the world axis `axis` (0 = x, 1 = y)."""
    qpos = env.fleet.qpos.copy()
    half = np.radians(deg) / 2
    qpos[i, 3:7] = (np.cos(half), 0.0, 0.0, 0.0)
    qpos[i, 4 + axis] = np.sin(half)
    return qpos


def test_assist_torque_turns_the_base_back_upright():
    """τ = s·(k_p·(z_b × ẑ) − k_d·ω_h): about −y for a base pitched about +y, about −x for
    one rolled about +x, |τ| = s·k_p·sin θ at rest; damping against the world angular
    velocity; no yaw torque; scale 0 or zero gains: none."""
    cfg = TaskConfig(assist_gains=(400.0, 40.0))
    env = LocomotionEnv('cassie', num_envs=3, seed=0, config=cfg)
    try:
        qpos = _tilted(env, 1, 1, 10.0)
        qpos[2] = _tilted(env, 2, 0, 10.0)[2]
        qvel = np.zeros_like(env.fleet.qvel)
        qvel[0, 3:6] = (1.0, 0.0, 2.0)                     # robot 0 upright, turning
        env.fleet.set_state(qpos, qvel)
        tau = env._assist_torque()
        s10 = 400.0 * np.sin(np.radians(10.0))
        np.testing.assert_allclose(tau, [[-40.0, 0, 0], [0, -s10, 0], [-s10, 0, 0]], atol=1e-9)
        env.assist_scale = 0.5
        np.testing.assert_allclose(env._assist_torque(), 0.5 * tau)
        env.assist_scale = 0.0
        assert env._assist_torque() is None
    finally:
        env.close()
    plain = LocomotionEnv('cassie', num_envs=1, seed=0)
    assert plain._assist_torque() is None
    plain.close()


def test_assist_deadband_is_a_wall():
    """With θ₀ = 6°: no torque (spring or damping) inside the band; past it the spring pulls
    on sin θ − sin θ₀ and the damping acts."""
    cfg = TaskConfig(assist_gains=(400.0, 40.0), assist_deadband_deg=6.0)
    env = LocomotionEnv('cassie', num_envs=3, seed=0, config=cfg)
    try:
        qpos = _tilted(env, 0, 1, 4.0)                     # inside the band
        qpos[1] = _tilted(env, 1, 1, 10.0)[1]              # past it, pitched about +y
        qpos[2] = _tilted(env, 2, 0, 10.0)[2]              # past it, rolled, and turning
        qvel = np.zeros_like(env.fleet.qvel)
        qvel[0, 3:6] = (1.0, 0.0, 0.0)
        qvel[2, 3:6] = (0.5, 0.0, 0.0)                     # about base x = world x here
        env.fleet.set_state(qpos, qvel)
        tau = env._assist_torque()
        pull = 400.0 * (np.sin(np.radians(10.0)) - np.sin(np.radians(6.0)))
        np.testing.assert_allclose(tau, [[0, 0, 0], [0, -pull, 0], [-pull - 20.0, 0, 0]],
                                   atol=1e-9)
    finally:
        env.close()


def test_assist_torque_cap_and_fallen_robots():
    """|τ| is saturated at assist_torque_max along its own direction (a spinning base past
    the band: the damping alone asks for 80·20·cos 30° ≈ 1,390 N m); a torque below the cap is kept;
    a fallen robot gets none; a cap without a harness, or a bad cap, raises."""
    gains = {'assist_gains': (800.0, 80.0), 'assist_deadband_deg': 6.0}
    envs = [LocomotionEnv('cassie', num_envs=3, seed=0, config=TaskConfig(**gains, **cap))
            for cap in ({}, {'assist_torque_max': 300.0})]
    try:
        for env in envs:
            qpos = _tilted(env, 0, 1, 30.0)                # pitched 30°, spinning about x
            qpos[1] = _tilted(env, 1, 1, 10.0)[1]          # pitched 10°, at rest: 49 N m
            qpos[2] = _tilted(env, 2, 0, 120.0)[2]         # base z axis down: falls
            qvel = np.zeros_like(env.fleet.qvel)
            qvel[0, 3] = 20.0
            env.fleet.set_state(qpos, qvel)
        free, capped = (env._assist_torque() for env in envs)
        assert np.linalg.norm(free[0]) > 1300.0
        np.testing.assert_allclose(np.linalg.norm(capped[0]), 300.0)
        np.testing.assert_allclose(capped[0] / 300.0, free[0] / np.linalg.norm(free[0]))
        np.testing.assert_allclose(capped[1], free[1])
        assert 0.0 < np.linalg.norm(free[1]) < 300.0
        for env in envs:
            env.step(np.zeros((3, env.act_dim)))
            assert env.fleet.fallen.tolist() == [False, False, True]
            tau = env._assist_torque()
            assert np.all(tau[2] == 0.0) and np.linalg.norm(tau[0]) > 0.0
    finally:
        for env in envs:
            env.close()
    with pytest.raises(ValueError, match='needs a harness'):
        TaskConfig(assist_torque_max=300.0)
    for bad in (-1.0, float('nan'), float('inf')):
        with pytest.raises(ValueError, match='assist_torque_max'):
            TaskConfig(**gains, assist_torque_max=bad)
    assert TaskConfig(**gains, assist_torque_max=300.0).for_evaluation().assist_torque_max == 0


def test_assist_deadband_charges_the_lean_as_tilt_cost():
    """Past θ₀ the training tilt cost is 1 although θ is far below the 15° threshold; inside
    the band, with the harness at scale 0 or without the deadband it is eq. 20's 0; a
    deadband without a harness raises."""
    def tilt_costs(deg, scale=1.0, **over):
        cfg = TaskConfig(**{'assist_gains': (800.0, 80.0), 'assist_deadband_deg': 6.0, **over})
        env = LocomotionEnv('cassie', num_envs=1, seed=0, config=cfg)
        try:
            env.reset(seed=0)
            env.fleet.set_state(_tilted(env, 0, 1, deg), np.zeros_like(env.fleet.qvel))
            env.assist_scale = scale
            return float(env.step(np.zeros((1, env.act_dim))).costs[0, 0])
        finally:
            env.close()
    assert tilt_costs(10.0) == 1.0
    assert tilt_costs(2.0) == 0.0
    assert tilt_costs(10.0, scale=0.0) == 0.0
    assert tilt_costs(10.0, assist_deadband_deg=0.0) == 0.0
    with pytest.raises(ValueError, match='needs a harness'):
        TaskConfig(assist_deadband_deg=6.0)                # a wall without gains
    cfg = TaskConfig(assist_gains=(800.0, 80.0), assist_deadband_deg=6.0)
    assert cfg.for_evaluation().assist_deadband_deg == 0.0
    for bad in (-1.0, 90.0, float('nan')):
        with pytest.raises(ValueError, match='assist_deadband_deg'):
            TaskConfig(assist_deadband_deg=bad)


def test_assist_damps_a_kicked_robot():
    def max_tilt(gains):
        env = LocomotionEnv('cassie', num_envs=2, seed=0,
                            config=TaskConfig(episode_length=200, assist_gains=gains))
        try:
            env.reset(seed=0)
            qvel = env.fleet.qvel.copy()
            qvel[:, 4] = 2.0                               # pitch rate kick, rad/s
            env.fleet.set_state(env.fleet.qpos.copy(), qvel)
            tilt = 0.0
            for _ in range(50):
                env.step(np.zeros((2, env.act_dim)))
                cos = tilt_cos(env.last_state.base_quat)
                tilt = max(tilt, float(np.arccos(np.clip(cos, -1, 1)).max()))
        finally:
            env.close()
        return tilt
    assert max_tilt((800.0, 80.0)) < 0.7 * max_tilt((0.0, 0.0))


def test_evaluation_never_assists():
    from sdac_ros.training.evaluate import evaluate

    act = lambda o: np.zeros((o.shape[0], 10))  # noqa: E731
    assist = {'assist_gains': [800.0, 80.0]}
    res = evaluate(act, robot='cassie', episodes=2, steps=30, seed=1, task_overrides=assist)
    plain = evaluate(act, robot='cassie', episodes=2, steps=30, seed=1)
    assert res.rms_vx == plain.rms_vx and res.cost_rates == plain.cost_rates


def test_assist_schedule_and_bad_settings():
    cfg = TaskConfig(assist_gains=(100.0, 10.0), assist_anneal_steps=1000)
    assert [cfg.assist_scale(t) for t in (0, 250, 1000, 5000)] == [1.0, 0.75, 0.0, 0.0]
    assert TaskConfig(assist_gains=(100.0, 0.0)).assist_scale(10 ** 9) == 1.0   # A = 0: kept
    assert TaskConfig(assist_gains=[1.0, 2.0]).assist_gains == (1.0, 2.0)       # from YAML
    assert cfg.for_evaluation().assist_gains == (0.0, 0.0)
    for bad in ((1.0,), (-1.0, 0.0), (float('nan'), 0.0)):
        with pytest.raises(ValueError, match='assist_gains'):
            TaskConfig(assist_gains=bad)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match='assist_anneal_steps'):
            TaskConfig(assist_anneal_steps=bad)
