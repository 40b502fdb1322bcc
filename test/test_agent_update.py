"""The SDAC agent: input guards, acting, the update and its policy-step gradients."""
import math

import numpy as np
import pytest
import torch
from torch.nn.utils import parameters_to_vector, vector_to_parameters

from sdac_ros.agent import SDAC, SDACConfig
from sdac_ros.agent.risk import mean_std_risk
from sdac_ros.agent.sdac import resolve_device

torch.set_num_threads(1)
OBS, ACT, K, STREAMS = 5, 2, 2, 4


def small_config(**over):
    base = dict(actor_hidden=(16, 16), critic_hidden=(16, 16), batch_size=400, latest_steps=80,
                segment_length=40, critic_epochs=3, random_start_steps=200, update_every=200,
                replay_size=2000, cost_limits=(0.1, 0.3), n_atoms=5, n_target_atoms=10)
    base.update(over)
    return SDACConfig.from_dict(base)


def transitions(rng, n=STREAMS, cost_p=0.2):
    return dict(obs=rng.normal(size=(n, OBS)), reward=rng.normal(size=n),
                costs=(rng.random((n, K)) < cost_p).astype(float),
                terminated=rng.random(n) < 0.01, truncated=rng.random(n) < 0.02,
                next_obs=rng.normal(size=(n, OBS)))


def filled_agent(steps=150, seed=0, cost_p=0.2, **over):
    agent = SDAC(OBS, ACT, K, small_config(seed=seed, **over), num_streams=STREAMS)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        tr = transitions(rng, cost_p=cost_p)
        a, logp = agent.act(tr['obs'])
        agent.observe(np.arange(STREAMS), tr['obs'], a, logp, tr['reward'], tr['costs'],
                      tr['terminated'], tr['truncated'], tr['next_obs'])
    return agent


def test_observe_rejects_non_finite_and_names_the_array():
    agent = SDAC(OBS, ACT, K, small_config(), num_streams=STREAMS)
    rng = np.random.default_rng(0)
    tr = transitions(rng)
    a, logp = agent.act(tr['obs'])
    args = dict(stream_ids=np.arange(STREAMS), obs=tr['obs'], action=a, mu_logp=logp,
                reward=tr['reward'], costs=tr['costs'], terminated=tr['terminated'],
                truncated=tr['truncated'], next_obs=tr['next_obs'])
    for name in ('obs', 'reward', 'costs', 'next_obs', 'action', 'mu_logp'):
        bad = np.array(args[name], dtype=float)
        bad.reshape(-1)[1] = np.nan if name != 'reward' else np.inf
        with pytest.raises(ValueError, match=f'^{name} contains NaN/inf'):
            agent.observe(**dict(args, **{name: bad}))
    with pytest.raises(ValueError, match=r'costs: expected shape \(4, 2\), got \(4, 3\)'):
        agent.observe(**dict(args, costs=np.zeros((STREAMS, 3))))
    with pytest.raises(ValueError, match=r'obs: expected shape \(4, 5\), got \(4, 6\)'):
        agent.observe(**dict(args, obs=np.zeros((STREAMS, 6))))
    with pytest.raises(ValueError, match='terminated'):
        agent.observe(**dict(args, terminated=np.full(STREAMS, 0.5)))
    with pytest.raises(ValueError, match='action'):
        agent.observe(**dict(args, action=np.full((STREAMS, ACT), 2.0)))
    assert agent.total_steps == 0 and len(agent.replay) == 0      # nothing was stored
    with pytest.raises(ValueError, match=r'obs: expected shape \(N, 5\)'):
        agent.act(np.zeros(OBS))
    with pytest.raises(ValueError, match='obs contains NaN'):
        agent.act(np.full((1, OBS), np.nan))
    with pytest.raises(ValueError, match='add_segment: missing'):
        agent.add_segment(0, {'obs': np.zeros((3, OBS))})


def test_constructor_validation():
    with pytest.raises(ValueError, match='cost_limits has 2 entries, but num_costs = 3'):
        SDAC(OBS, ACT, 3, small_config())
    with pytest.raises(ValueError, match='ε'):
        SDAC(OBS, ACT, K, small_config(trust_region_eps=0.0))
    with pytest.raises(ValueError, match='obs_dim'):
        SDAC(0, ACT, K, small_config())
    assert resolve_device('auto').type == ('cuda' if torch.cuda.is_available() else 'cpu')
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match='CUDA is not available'):
            SDAC(OBS, ACT, K, small_config(), device='cuda')


def test_random_start_then_actor():
    agent = SDAC(OBS, ACT, K, small_config(random_start_steps=8), num_streams=STREAMS)
    obs = np.random.default_rng(1).normal(size=(STREAMS, OBS))
    a, logp = agent.act(obs)
    np.testing.assert_allclose(logp, -ACT * math.log(2.0), rtol=1e-6)   # uniform μ
    agent.total_steps = 8
    a, logp = agent.act(obs)
    with torch.no_grad():
        expect = agent.actor.log_prob(agent.normalizer.normalize(torch.tensor(obs).float()),
                                      torch.tensor(a))
    np.testing.assert_allclose(logp, expect.numpy(), rtol=1e-5, atol=1e-5)
    det1, _ = agent.act(obs, deterministic=True)
    det2, _ = agent.act(obs, deterministic=True)
    np.testing.assert_array_equal(det1, det2)
    assert not agent.should_update()


@pytest.mark.parametrize('over', [
    {}, {'distributional': False}, {'surrogate': 'v'}, {'surrogate': 'v', 'distributional': False},
    {'risk': 'cvar', 'risk_level': 0.5}, {'risk_level': 0.25}, {'entropy': 'adaptive'},
    {'critic_minibatch': 100}, {'policy_states': 300}, {'policy_states': 300, 'surrogate': 'v'},
])
def test_update_runs_for_every_variant(over):
    agent = filled_agent(**over)
    assert agent.should_update()
    params0 = parameters_to_vector(agent.actor.parameters()).detach().clone()
    critic0 = parameters_to_vector(agent.critics.parameters()).detach().clone()
    stats = agent.update()
    assert not agent.should_update()
    assert all(math.isfinite(v) for v in stats.values()), stats
    assert sum(stats[f'step/{k}'] for k in ('trust_region', 'recovery', 'none')) == 1.0
    for key in ('critic_loss/reward', 'critic_loss/cost0', 'critic_loss/cost1', 'F/0', 'F/1',
                'd/0', 'J', 'kl', 'time/critic', 'time/td_targets', 'time/policy',
                'log_std/saturated', 'log_std/mean'):
        assert key in stats
    assert stats['d/0'] == pytest.approx(0.1 / (1 - 0.99))
    assert 0.0 <= stats['log_std/saturated'] <= 1.0
    assert not torch.equal(critic0, parameters_to_vector(agent.critics.parameters()))
    moved = not torch.equal(params0, parameters_to_vector(agent.actor.parameters()))
    assert moved == bool(stats['line_search/accepted'])
    if stats['line_search/accepted']:
        assert stats['kl'] <= 1.5 * agent.cfg.trust_region_eps
        assert stats['kl'] > 0


def test_policy_states_feed_the_policy_step_independent_replay_states():
    agent = filled_agent(policy_states=321)
    seen = {}
    original = agent._policy_step

    def spy(obs_n, action, mu_logp, frozen=None):
        seen['shapes'] = (tuple(obs_n.shape), tuple(action.shape), tuple(mu_logp.shape))
        seen['obs'] = obs_n.clone()
        return original(obs_n, action, mu_logp, frozen)

    agent._policy_step = spy
    agent.update()
    assert seen['shapes'] == ((321, OBS), (321, ACT), (321,))
    # normalised stored states: each row is one of the replay's states, normalised
    stored = agent.normalizer.normalize(agent.replay.data['obs'].reshape(-1, OBS))
    dist = torch.cdist(seen['obs'], stored,
                       compute_mode='donot_use_mm_for_euclid_dist').min(dim=1).values
    assert float(dist.max()) < 1e-5
    agent = filled_agent(policy_states=321, policy_window=40)   # 10 newest steps per stream
    agent._policy_step = spy
    agent.update()
    newest = agent.normalizer.normalize(
        agent.replay.data['obs'][:, agent.replay.size[0] - 10:agent.replay.size[0]].reshape(-1, OBS))
    dist = torch.cdist(seen['obs'], newest,
                       compute_mode='donot_use_mm_for_euclid_dist').min(dim=1).values
    assert float(dist.max()) < 1e-5
    agent = filled_agent()                                  # 0: the segment batch
    agent._policy_step = spy
    agent.update()
    assert seen['shapes'][0] == (agent.cfg.batch_size, OBS)
    with pytest.raises(ValueError, match='policy_states'):
        small_config(policy_states=-1)


def test_adaptive_entropy_moves_beta_towards_target():
    agent = filled_agent(entropy='adaptive', entropy_coef=0.5, target_entropy=100.0)
    agent.update()
    assert agent.beta > 0.5                 # entropy below the target → β grows
    agent = filled_agent(entropy='adaptive', entropy_coef=0.5, target_entropy=-100.0)
    agent.update()
    assert agent.beta < 0.5


def test_violated_constraint_triggers_recovery():
    agent = filled_agent(steps=150, cost_p=1.0, cost_limits=(0.001, 0.001), critic_epochs=30,
                         critic_lr=3e-3)
    stats = agent.update()
    assert stats['F/0'] > stats['d/0'] and stats['F/1'] > stats['d/1']
    assert stats['step/recovery'] == 1.0
    if stats['line_search/accepted']:
        assert stats['F_new/0'] < stats['F/0'] or stats['F_new/1'] < stats['F/1']


def _naive_surrogates(agent, obs_n, noise):
    """J and F_k written plainly: separate critic calls, autograd through everything."""
    cfg, beta = agent.cfg, agent.beta
    mean, log_std = agent.actor.dist_params(obs_n)
    u = mean + noise * log_std.exp()
    a = torch.tanh(u)
    logp = (torch.distributions.Normal(mean, log_std.exp()).log_prob(u)
            - torch.log(1 - a ** 2)).sum(-1)
    atoms = agent.critics(obs_n, a)                       # (S, C, N, M)
    x_j = atoms[0].mean() - beta * logp.mean()
    x_f = [mean_std_risk(atoms[k + 1], cfg.risk_level) for k in range(K)]
    return [x / (1 - cfg.gamma) for x in [x_j] + x_f]     # gradients of [X − γX_old]/(1−γ)


@pytest.mark.parametrize('risk_level', [1.0, 0.5])
def test_policy_gradients_match_naive_autograd(risk_level):
    agent = filled_agent(risk_level=risk_level, entropy_coef=0.05)
    agent.update()                                        # train the critics a little
    agent.actor.double()
    agent.critics.double()
    batch = agent.replay.sample_segments(5, 40, 0, torch.Generator().manual_seed(0))
    obs_n = agent.normalizer.normalize(batch.obs.reshape(-1, OBS).double())
    action = batch.action.reshape(-1, ACT).double()
    mu = batch.mu_logp.reshape(-1).double()
    noise = torch.randn(obs_n.shape[0], ACT, generator=torch.Generator().manual_seed(1),
                        dtype=torch.float64)
    params = list(agent.actor.parameters())
    for p in agent.critics.parameters():
        p.requires_grad_(False)
    sur = agent.policy_surrogates(obs_n, action, mu, noise)
    naive = _naive_surrogates(agent, obs_n, noise)
    grads = [parameters_to_vector(torch.autograd.grad(x, params, retain_graph=True))
             for x in naive]
    torch.testing.assert_close(sur.g, grads[0], rtol=1e-8, atol=1e-10)
    for k in range(K):
        torch.testing.assert_close(sur.B[:, k], grads[k + 1], rtol=1e-8, atol=1e-10)
    # at ψ_old the surrogates equal the risk values and the KL is zero
    j, f, kl = sur.evaluate(sur.params0)
    assert j == pytest.approx(sur.J0, rel=1e-10) and kl == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(f, sur.F0, rtol=1e-10)
    assert float(naive[1].detach() * (1 - agent.cfg.gamma)) == pytest.approx(sur.F0[0], rel=1e-10)
    # first-order check of the real evaluation along g: J(ψ + h·g) − J(ψ) ≈ h‖g‖²
    h = 1e-4 / float(sur.g.norm())
    j1, _, _ = sur.evaluate(sur.params0 + h * sur.g)
    assert (j1 - sur.J0) == pytest.approx(h * float(sur.g @ sur.g), rel=1e-2)
    vector_to_parameters(sur.params0, params)


def test_v_surrogate_gradient_by_finite_differences():
    agent = filled_agent(surrogate='v', risk_level=0.5)
    agent.update()
    agent.actor.double()
    agent.critics.double()
    batch = agent.replay.sample_segments(5, 40, 0, torch.Generator().manual_seed(0))
    obs_n = agent.normalizer.normalize(batch.obs.reshape(-1, OBS).double())
    action = batch.action.reshape(-1, ACT).double()
    mu = batch.mu_logp.reshape(-1).double()
    noise = torch.randn(obs_n.shape[0], ACT, generator=torch.Generator().manual_seed(1),
                        dtype=torch.float64)
    for p in agent.critics.parameters():
        p.requires_grad_(False)
    sur = agent.policy_surrogates(obs_n, action, mu, noise)
    v = torch.randn(sur.params0.shape, generator=torch.Generator().manual_seed(2),
                    dtype=torch.float64)
    h = 1e-5
    jp, fp, _ = sur.evaluate(sur.params0 + h * v)
    jm, fm, _ = sur.evaluate(sur.params0 - h * v)
    assert (jp - jm) / (2 * h) == pytest.approx(float(sur.g @ v), rel=1e-5, abs=1e-8)
    np.testing.assert_allclose((fp - fm) / (2 * h), (sur.B.t() @ v).numpy(), rtol=1e-5,
                               atol=1e-8)


def frozen_tail_agent(frozen_from, steps=150, **over):
    """Every stream's robot 'falls' at step `frozen_from`: from then on its observation
    repeats and next_obs == obs (the locomotion task's frozen fallen robot), cost 1."""
    agent = SDAC(OBS, ACT, K, small_config(random_start_steps=0, **over), num_streams=STREAMS)
    rng = np.random.default_rng(3)
    frozen_obs = rng.normal(size=(STREAMS, OBS)) + 10.0     # far from every live observation
    for t in range(steps):
        tr = transitions(rng)
        tr['terminated'][:] = False
        tr['truncated'][:] = False
        if t >= frozen_from:
            tr['obs'], tr['next_obs'] = frozen_obs.copy(), frozen_obs.copy()
            tr['costs'][:] = 1.0
        a, logp = agent.act(tr['obs'])
        agent.observe(np.arange(STREAMS), tr['obs'], a, logp, tr['reward'], tr['costs'],
                      tr['terminated'], tr['truncated'], tr['next_obs'])
    return agent, frozen_obs


def captured_policy_states(agent):
    """Run one update and return the (normalised) states its policy step used."""
    seen = []
    inner = agent._policy_step

    def spy(obs_n, action, mu_logp, frozen=None):
        seen.append(obs_n.clone())
        return inner(obs_n, action, mu_logp, frozen)
    agent._policy_step = spy
    stats = agent.update()
    return (seen[0] if seen else None), stats


def test_live_transitions_marks_repeated_observations():
    from sdac_ros.agent.sdac import live_transitions
    obs = torch.tensor([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    nxt = torch.tensor([[1.0, 2.0], [3.0, 4.5], [5.0, 6.0 + 1e-6]])
    assert live_transitions(obs, nxt).tolist() == [False, True, True]


@pytest.mark.parametrize('policy_states', [0, 300])
def test_policy_frozen_drop_keeps_fallen_states_out_of_the_policy_step(policy_states):
    # the newest 40 steps of every stream are frozen: the latest segments hold them for sure
    for mode in ('act', 'drop'):
        agent, frozen_obs = frozen_tail_agent(110, policy_frozen=mode,
                                              policy_states=policy_states)
        used, stats = captured_policy_states(agent)
        frozen_n = agent.normalizer.normalize(torch.as_tensor(frozen_obs, dtype=used.dtype))
        frozen_rows = (used.unsqueeze(1) - frozen_n).abs().amax(-1).min(1).values < 1e-6
        if mode == 'drop':
            assert not bool(frozen_rows.any())
            assert 0.0 < stats['policy_states/frozen'] < 1.0
            assert used.shape[0] == round((1 - stats['policy_states/frozen'])
                                          * (policy_states or 400))
        else:
            assert bool(frozen_rows.any()) and 'policy_states/frozen' not in stats
        assert math.isfinite(stats['F/0'])


def stream_marked_agent(**over):
    """Every observation's first entry is its stream id × 100 (so the policy step's states
    name their stream after normalisation: sorted by that entry, streams stay apart)."""
    over.setdefault('batch_size', 1200)     # 30 segments: every stream's among them
    agent = SDAC(OBS, ACT, K, small_config(random_start_steps=0, **over), num_streams=STREAMS)
    rng = np.random.default_rng(4)
    for _ in range(150):
        tr = transitions(rng)
        tr['obs'][:, 0] = tr['next_obs'][:, 0] = 100.0 * np.arange(STREAMS)
        a, logp = agent.act(tr['obs'])
        agent.observe(np.arange(STREAMS), tr['obs'], a, logp, tr['reward'], tr['costs'],
                      tr['terminated'], tr['truncated'], tr['next_obs'])
    return agent


def used_streams(agent, used):
    """The stream of each policy-step state of a stream_marked_agent."""
    raw = used[:, 0] * agent.normalizer.std[0] + agent.normalizer.mean[0]
    return torch.round(raw / 100.0).long()


@pytest.mark.parametrize('policy_states', [0, 300])
def test_policy_streams_keep_the_other_streams_out_of_the_policy_step(policy_states):
    """SDAC.set_policy_streams (TrainConfig.explorer_states 'drop'): J, F_k and the step use
    the marked streams' states only; the critics still learn on every stream."""
    agent = stream_marked_agent(policy_states=policy_states)
    used, stats = captured_policy_states(agent)
    assert set(used_streams(agent, used).tolist()) == set(range(STREAMS))
    assert 'policy_states/other_streams' not in stats
    agent = stream_marked_agent(policy_states=policy_states)
    agent.set_policy_streams([0, 2])
    seen_by_critics = []
    inner = agent._critic_epochs

    def spy(obs_n, action, targets):
        seen_by_critics.append(obs_n.clone())
        return inner(obs_n, action, targets)
    agent._critic_epochs = spy
    used, stats = captured_policy_states(agent)
    assert set(used_streams(agent, used).tolist()) == {0, 2}
    assert set(used_streams(agent, seen_by_critics[0]).tolist()) == set(range(STREAMS))
    if policy_states:
        assert used.shape[0] == policy_states
    else:   # the batch's segments of streams 1 and 3 are left out, and counted
        share = stats['policy_states/other_streams']
        assert 0.0 < share < 1.0 and used.shape[0] == round((1 - share) * 1200)
    assert math.isfinite(stats['F/0']) and math.isfinite(stats['kl'])
    agent.set_policy_streams(None)
    assert agent.policy_streams is None


def test_policy_streams_take_no_step_when_the_batch_holds_none_of_them(monkeypatch):
    agent = stream_marked_agent()
    agent.set_policy_streams([3])
    real = agent.replay.sample_segments

    def without_stream_3(*args, **kwargs):      # a batch drawn from streams 0-2 only
        batch = real(*args, **kwargs)
        batch.stream = torch.where(batch.stream == 3, torch.zeros_like(batch.stream),
                                   batch.stream)
        return batch
    monkeypatch.setattr(agent.replay, 'sample_segments', without_stream_3)
    before = parameters_to_vector(agent.actor.parameters()).clone()
    stats = agent.update()
    assert stats['step/none'] == 1.0 and stats['policy_states/other_streams'] == 1.0
    assert torch.equal(parameters_to_vector(agent.actor.parameters()), before)


def test_policy_streams_bad_ids_raise():
    agent = filled_agent(steps=5)
    for bad in ([], [4], [-1], [0, 0]):
        with pytest.raises(ValueError, match='policy streams'):
            agent.set_policy_streams(bad)


@pytest.mark.parametrize('mode', ['drop', 'fixed'])
def test_policy_frozen_takes_no_step_when_every_state_is_frozen(mode):
    agent, _ = frozen_tail_agent(0, policy_frozen=mode)
    before = parameters_to_vector(agent.actor.parameters()).clone()
    stats = agent.update()
    assert stats['step/none'] == 1.0 and stats['policy_states/frozen'] == 1.0
    assert torch.equal(parameters_to_vector(agent.actor.parameters()), before)


def test_policy_frozen_fixed_keeps_the_values_and_drops_the_gradients():
    # risk-neutral costs and β = 0: J and F_k are means over states, so the frozen states'
    # share of the gradient is exactly separable
    agent = filled_agent(risk_level=1.0, entropy_coef=0.0)
    for p in agent.critics.parameters():
        p.requires_grad_(False)
    rng = torch.Generator().manual_seed(0)
    n = 64
    obs_n = torch.randn(n, OBS, generator=rng)
    action = torch.rand(n, ACT, generator=rng) * 1.8 - 0.9
    mu_logp = torch.zeros(n)
    noise = torch.randn(n, ACT, generator=rng)
    frozen = torch.zeros(n, dtype=torch.bool)
    frozen[::3] = True
    live = ~frozen
    act = agent.policy_surrogates(obs_n, action, mu_logp, noise)
    fixed = agent.policy_surrogates(obs_n, action, mu_logp, noise, frozen)
    only_live = agent.policy_surrogates(obs_n[live], action[live], mu_logp[live], noise[live])
    # values: the frozen states count at π_old's action, as with every state ('act')
    assert fixed.J0 == pytest.approx(act.J0, rel=1e-6)
    np.testing.assert_allclose(fixed.F0, act.F0, rtol=1e-6)
    # gradients: only the live states', weighted by their share of the batch
    share = float(live.float().mean())
    torch.testing.assert_close(fixed.g, share * only_live.g, rtol=1e-4, atol=1e-7)
    torch.testing.assert_close(fixed.B, share * only_live.B, rtol=1e-4, atol=1e-7)
    assert not torch.allclose(fixed.g, act.g, rtol=1e-3)
    # the line search's values: frozen states stay put when ψ moves; the KL is the live one
    step = 0.05 * torch.randn(fixed.params0.shape, generator=rng)
    j_f, f_f, kl_f = fixed.evaluate(fixed.params0 + step)
    j_l, f_l, kl_l = only_live.evaluate(only_live.params0 + step)
    assert kl_f == pytest.approx(kl_l, rel=1e-5)
    j_a, f_a, _ = act.evaluate(act.params0 + step)
    assert j_f != pytest.approx(j_a, rel=1e-9)
    vector_to_parameters(fixed.params0, agent.actor.parameters())


def test_policy_frozen_fixed_update_runs_and_logs_the_frozen_share():
    agent, frozen_obs = frozen_tail_agent(110, policy_frozen='fixed')
    used, stats = captured_policy_states(agent)
    frozen_n = agent.normalizer.normalize(torch.as_tensor(frozen_obs, dtype=used.dtype))
    frozen_rows = (used.unsqueeze(1) - frozen_n).abs().amax(-1).min(1).values < 1e-6
    assert bool(frozen_rows.any())          # kept in the batch, held fixed inside the step
    assert 0.0 < stats['policy_states/frozen'] < 1.0 and math.isfinite(stats['kl'])


def test_policy_frozen_config():
    assert small_config().policy_frozen == 'act'
    with pytest.raises(ValueError, match="policy_frozen must be 'act', 'drop' or 'fixed'"):
        small_config(policy_frozen='skip')
    with pytest.raises(ValueError, match="'fixed' needs surrogate 'q'"):
        small_config(policy_frozen='fixed', surrogate='v')
    # the option's first name (session 12's bool) is gone: an unknown key, named
    with pytest.raises(KeyError, match='policy_skip_frozen'):
        small_config(policy_skip_frozen=True)


def test_step_check_vetoes_a_step_that_lets_more_robots_fall():
    """SDAC.set_step_check (TrainConfig.step_check_robots): the check runs on ψ_old and then
    on the line search's step ψ; more falls at ψ → no step, the actor stays at ψ_old."""
    for falls, vetoed in (((0, 1), True), ((2, 2), False), ((3, 1), False)):
        agent = filled_agent()
        seen = []

        def check(a, falls=falls, seen=seen):
            seen.append(parameters_to_vector(a.actor.parameters()).clone())
            return falls[len(seen) - 1]
        agent.set_step_check(check)
        before = parameters_to_vector(agent.actor.parameters()).clone()
        stats = agent.update()
        assert stats['line_search/accepted'] == (0.0 if vetoed else 1.0)
        assert len(seen) == 2 and torch.equal(seen[0], before)
        assert not torch.equal(seen[1], before)          # the check saw the stepped actor
        assert stats['step_check/vetoed'] == float(vetoed)
        assert (stats['step_check/falls_old'], stats['step_check/falls_new']) == falls
        after = parameters_to_vector(agent.actor.parameters())
        assert torch.equal(after, before) if vetoed else torch.equal(after, seen[1])


def test_step_check_off_and_bad_values():
    agent = filled_agent()
    stats = agent.update()
    assert agent.step_check is None and not any(k.startswith('step_check/') for k in stats)
    with pytest.raises(ValueError, match='step check must be callable'):
        agent.set_step_check(3)
    agent.set_step_check(lambda a: 0)
    agent.set_step_check(None)
    assert agent.step_check is None
