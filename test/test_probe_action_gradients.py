"""bench/probe_action_gradients.py: the perturbed rollouts and the per-state directions."""
import numpy as np
import pytest
import torch
from bench_module import load_bench


@pytest.fixture(scope='module')
def probe():
    return load_bench('probe_action_gradients')


@pytest.fixture(scope='module')
def agent():
    from sdac_ros.agent import SDAC, SDACConfig
    from sdac_ros.task import LocomotionEnv
    env = LocomotionEnv('mini_cheetah', num_envs=1, seed=0)
    obs_dim, act_dim = env.obs_dim, env.act_dim
    env.close()
    cfg = SDACConfig(actor_hidden=(32, 32), critic_hidden=(32, 32))
    return SDAC(obs_dim, act_dim, 3, cfg, device='cpu')


def test_row_cosines(probe):
    x = torch.tensor([[1.0, 0.0], [1.0, 1.0], [0.0, 0.0]])
    y = torch.tensor([[2.0, 0.0], [-1.0, -1.0], [1.0, 0.0]])
    np.testing.assert_allclose(probe.row_cosines(x, y).numpy(), [1.0, -1.0, 0.0], atol=1e-6)


def test_unit_gradient_descends_the_critic(probe, agent):
    """A small step along −u lowers each state's risk: u is the per-state ascent direction."""
    o = torch.randn(16, agent.obs_dim)
    a0 = torch.zeros(16, agent.act_dim)
    u = probe.unit_action_gradient(agent, o, a0, 1)
    np.testing.assert_allclose(u.norm(dim=1).numpy(), 1.0, atol=1e-5)
    with torch.no_grad():
        before = probe.risk_per_state(agent, o, a0, 1)
        after = probe.risk_per_state(agent, o, a0 - 1e-3 * u, 1)
    assert (after < before).all()


def test_perturbed_rollouts(probe, agent):
    """ε = 0 is the policy itself in every mode; each mode returns K cost rates."""
    run = lambda mode, eps: probe.perturbed_rollout(agent, {'episode_length': 100},  # noqa: E731
                                                    'mini_cheetah', mode, eps, 1, 2, 5, 3)
    c0, r0 = run('none', 0.0)
    assert c0.shape == (3,)
    for mode in ('descent', 'ascent', 'random', 'reward'):
        c, r = run(mode, 0.0)
        np.testing.assert_allclose(c, c0)
        assert r == r0
    c, r = run('random', 0.3)
    assert r != r0
    with pytest.raises(ValueError, match='mode'):
        run('sideways', 0.1)


def test_critic_units_count_live_units_and_states_without_an_action_gradient(probe):
    """A critic whose second layer is cut off everywhere (large negative biases) is constant
    in a: every state then counts as dead and as having no action gradient."""
    from sdac_ros.agent import SDAC, SDACConfig
    agent = SDAC(6, 2, 2, SDACConfig(actor_hidden=(16, 16), critic_hidden=(16, 16),
                                     cost_limits=(0.1, 0.2)),
                 device='cpu')
    o, a0 = torch.randn(40, 6), torch.rand(40, 2) * 2 - 1
    rows = probe.critic_units(agent, o, a0)
    assert len(rows) == 3
    for row in rows:
        assert row['zero_grad'] == 0.0 and 0.0 < row['live_median_1'] < 1.0
        assert row['dead_1'] == 0.0 and set(row) == {'zero_grad', 'live_median_1', 'dead_1',
                                                     'live_median_2', 'dead_2'}
    c = agent.critics.n_critics
    with torch.no_grad():                      # kill the tilt critics' (signal 1) layer 2
        agent.critics.biases[0][c:2 * c].sub_(100.0)
    rows = probe.critic_units(agent, o, a0)
    assert rows[1]['zero_grad'] == 1.0 and rows[1]['dead_2'] == 1.0
    assert rows[1]['live_median_2'] == 0.0 and rows[1]['dead_1'] == 0.0
    assert rows[0]['zero_grad'] == 0.0 and rows[2]['zero_grad'] == 0.0
