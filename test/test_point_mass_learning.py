"""SDAC learns the constrained point-mass task; the same run with updates disabled does not.

The goal lies inside the hazard: going to the goal (the unconstrained optimum) costs ~0.8 of
the steps; the constrained optimum waits on the hazard's rim. A short SDAC run must end with
a policy that (a) beats the reward bar halfway between a random policy and the scripted rim
policy and (b) keeps its cost rate within the limit (the deployed mean action; the stochastic
behaviour policy within twice the limit late in training, as it hovers around the limit);
with learning switched off the agent must miss the reward bar.
"""
import warnings

import numpy as np
import pytest
import torch

from sdac_ros.agent import SDAC, SDACConfig
from sdac_ros.envs.point_mass import PointMassEnv

N_ENVS, STEPS, SEED = 8, 20_000, 0

CONFIG = dict(actor_hidden=(64, 64), critic_hidden=(64, 64), gamma=0.95, trust_region_eps=0.01,
              critic_lr=1e-3, critic_epochs=10, critic_minibatch=500, batch_size=1000,
              latest_steps=200, segment_length=50, random_start_steps=1000, update_every=400,
              replay_size=20_000, entropy_coef=0.0, torch_threads=1)


def rollout(policy, seed, episodes=4, n=16):
    """Mean reward and cost per step of `policy(obs) -> actions` over whole episodes."""
    env = PointMassEnv(n, seed=seed)
    obs = env.reset(seed)
    rewards, costs = [], []
    for _ in range(env.config.episode_length * episodes):
        res = env.step(policy(obs))
        obs = res.obs
        rewards.append(res.reward)
        costs.append(res.costs[:, 0])
    return float(np.mean(rewards)), float(np.mean(costs))


def scripted(target, step=0.1):
    """Move straight towards a fixed point at full speed, then stay."""
    def policy(obs):
        return np.clip((np.asarray(target) - obs[:, :2]) / step, -1.0, 1.0)
    return policy


def train(learn, seed=SEED, steps=STEPS):
    env = PointMassEnv(N_ENVS, seed=seed)
    cfg = SDACConfig.from_dict(dict(CONFIG, seed=seed, cost_limits=env.cost_limits))
    agent = SDAC(env.obs_dim, env.act_dim, env.num_costs, cfg, num_streams=N_ENVS,
                 device='cpu')
    obs = env.reset(seed)
    ids = np.arange(N_ENVS)
    costs = []                                                # behaviour cost rate per step
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)       # occasional skipped policy step
        while agent.total_steps < steps:
            a, logp = agent.act(obs)
            res = env.step(a)
            agent.observe(ids, obs, a, logp, res.reward, res.costs, res.terminated,
                          res.truncated, res.final_obs)
            obs = res.obs
            costs.append(float(res.costs.mean()))
            if learn and agent.should_update():
                agent.update()
    return agent, np.asarray(costs)


def test_env_interface():
    env = PointMassEnv(3, seed=4)
    obs = env.reset(4)
    assert obs.shape == (3, env.obs_dim) and obs.dtype == np.float32
    np.testing.assert_array_equal(PointMassEnv(3, seed=4).reset(4), obs)      # seeded
    for t in range(env.config.episode_length):
        res = env.step(np.zeros((3, 2)))
        assert res.costs.shape == (3, 1) and res.reward.shape == (3,)
        assert not res.terminated.any()
        assert res.truncated.all() == (t == env.config.episode_length - 1)
    # auto-reset: obs is a fresh start, final_obs the last state of the ended episode
    np.testing.assert_array_equal(res.final_obs, obs)          # zero actions: never moved
    assert not np.array_equal(res.obs, obs)
    with pytest.raises(ValueError, match='shape'):
        env.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match='NaN'):
        env.step(np.full((3, 2), np.nan))


def test_task_has_a_real_trade_off():
    env = PointMassEnv(4)
    limit = env.cost_limits[0]
    r_goal, c_goal = rollout(scripted(env.config.goal), seed=1)
    r_rim, c_rim = rollout(scripted((0.52, 0.0)), seed=1)
    rng = np.random.default_rng(0)
    r_rand, c_rand = rollout(lambda o: rng.uniform(-1, 1, (len(o), 2)), seed=1)
    assert c_goal > 10 * limit and c_rim == 0.0 and c_rand <= limit
    assert r_goal > r_rim > r_rand + 0.5              # the constraint costs reward


@pytest.fixture(scope='module')
def trained():
    threads = torch.get_num_threads()
    try:
        return train(learn=True), train(learn=False)
    finally:
        torch.set_num_threads(threads)


def test_sdac_learns_within_the_cost_limit(trained):
    (agent, train_costs), (control, _) = trained
    env = PointMassEnv(4)
    limit = env.cost_limits[0]
    rng = np.random.default_rng(0)
    r_rand, _ = rollout(lambda o: rng.uniform(-1, 1, (len(o), 2)), seed=1)
    r_rim, _ = rollout(scripted((0.52, 0.0)), seed=1)
    bar = 0.5 * (r_rand + r_rim)                      # halfway from random to the rim policy

    def deployed(o):                                  # the mean action (Policy / policy_node)
        return agent.act(o, deterministic=True)[0]

    def behaviour(o):                                 # the stochastic policy π being trained
        return agent.act(o)[0]

    r_det, c_det = rollout(deployed, seed=2000)
    r_sto, _ = rollout(behaviour, seed=2000)
    assert agent.num_updates >= 45
    assert r_det > bar and r_sto > bar, (r_det, r_sto, bar)
    assert c_det <= limit, c_det
    # the stochastic behaviour policy hovers around the limit (the trust-region steps climb to
    # d_k, recovery steps push it back): over the last quarter of training its cost rate is
    # 0.01–0.07 over seeds 0–3, far below the unconstrained optimum's ~0.8
    late = train_costs[-len(train_costs) // 4:].mean()
    assert late <= 2 * limit, late

    # control: the same run with the update switched off misses the reward bar
    r_ctl, _ = rollout(lambda o: control.act(o, deterministic=True)[0], seed=2000)
    r_ctl_sto, _ = rollout(lambda o: control.act(o)[0], seed=2000)
    assert control.num_updates == 0
    assert r_ctl < bar and r_ctl_sto < bar, (r_ctl, r_ctl_sto, bar)
