"""Actor (squashed Gaussian) and the batched quantile critics."""
import math

import numpy as np
import pytest
import torch

from sdac_ros.agent.networks import (Actor, QuantileCritics, gaussian_kl, quantile_regression_loss,
                                     quantile_taus, squashed_log_prob)

torch.set_num_threads(1)


def test_squashed_log_prob_is_a_density():
    """1-D: ∫ π(a) da over (−1, 1) = 1, and it matches the change of variables."""
    mean, log_std = torch.tensor([[0.3]]), torch.tensor([[-0.2]])
    a = torch.linspace(-0.999999, 0.999999, 400001)[:, None]
    u = torch.atanh(a)
    logp = squashed_log_prob(u, mean.expand_as(u), log_std.expand_as(u))
    dens = torch.exp(logp).double().numpy()
    assert np.trapezoid(dens, a[:, 0].double().numpy()) == pytest.approx(1.0, abs=1e-3)
    normal = torch.distributions.Normal(mean[0, 0], log_std.exp()[0, 0])
    expected = normal.log_prob(u[:, 0]) - torch.log(1 - a[:, 0] ** 2)
    mid = slice(1000, -1000)
    torch.testing.assert_close(logp[mid], expected[mid], rtol=1e-4, atol=1e-4)


def test_actor_sample_and_log_prob_agree():
    torch.manual_seed(0)
    actor = Actor(5, 3, (16, 16))
    obs = torch.randn(64, 5)
    noise = torch.randn(64, 3)
    a, logp = actor.sample(obs, noise)
    assert a.shape == (64, 3) and logp.shape == (64,)
    assert bool((a.abs() < 1).all())
    torch.testing.assert_close(actor.log_prob(obs, a), logp, rtol=1e-4, atol=1e-4)
    mean, log_std = actor.dist_params(obs)
    torch.testing.assert_close(a, torch.tanh(mean + noise * log_std.exp()))
    det, _ = actor.sample(obs, deterministic=True)
    torch.testing.assert_close(det, torch.tanh(mean))
    # saturated stored actions (exactly ±1) give finite log-probs
    assert torch.isfinite(actor.log_prob(obs[:2], torch.ones(2, 3))).all()


def test_log_std_clamped():
    actor = Actor(2, 1, (4,), log_std_min=-3.0, log_std_max=1.0)
    with torch.no_grad():
        actor.head.bias[1] = 50.0
    assert float(actor.dist_params(torch.zeros(1, 2))[1].detach()) == 1.0
    with torch.no_grad():
        actor.head.bias[1] = -50.0
    assert float(actor.dist_params(torch.zeros(1, 2))[1].detach()) == -3.0


def test_log_std_saturation_reports_where_the_clamp_blocks_the_gradient():
    actor = Actor(2, 2, (4,), log_std_min=-3.0, log_std_max=1.0, head_gain=0.0)
    obs = torch.randn(5, 2)
    with torch.no_grad():
        actor.head.bias[2:] = torch.tensor([0.0, 0.0])      # inside the bounds: σ free
    assert actor.log_std_saturation(actor.raw_dist_params(obs)[1]) == 0.0
    with torch.no_grad():
        actor.head.bias[2:] = torch.tensor([2.0, 0.0])      # one dim above the cap
    assert actor.log_std_saturation(actor.raw_dist_params(obs)[1]) == 0.5
    # and indeed no gradient reaches the saturated dim's head bias
    _, log_std = actor.dist_params(obs)
    log_std.sum().backward()
    assert actor.head.bias.grad[2] == 0.0 and actor.head.bias.grad[3] != 0.0
    with torch.no_grad():
        actor.head.bias[2:] = torch.tensor([-5.0, 3.0])     # below the floor and above the cap
    assert actor.log_std_saturation(actor.raw_dist_params(obs)[1]) == 1.0


def test_gaussian_kl():
    m0, s0 = torch.tensor([[0.0, 1.0]]), torch.tensor([[0.0, -1.0]])
    assert float(gaussian_kl(m0, s0, m0, s0)) == pytest.approx(0.0, abs=1e-7)
    # KL(N(0,1) ‖ N(1, e²)) = 1 + (1 + 1)/(2e²) − ½  (first dim only)
    m1, s1 = torch.tensor([[1.0, 1.0]]), torch.tensor([[1.0, -1.0]])
    assert float(gaussian_kl(m0, s0, m1, s1)) == pytest.approx(0.5 + 1 / math.e ** 2, rel=1e-6)


def test_batched_critics_equal_separate_mlps():
    torch.manual_seed(1)
    s, c, m, obs_dim, act_dim, h = 3, 2, 5, 6, 2, (8, 7)
    crit = QuantileCritics(obs_dim, act_dim, s, c, m, h)
    obs, act = torch.randn(10, obs_dim), torch.randn(10, act_dim)
    out = crit(obs, act)
    assert out.shape == (s, c, 10, m)
    w_in = torch.cat([crit.w_obs, crit.w_act]).view(obs_dim + act_dim, s * c, h[0])
    for e in range(s * c):
        x = torch.relu(torch.cat([obs, act], 1) @ w_in[:, e] + crit.b_in[e])
        x = torch.relu(x @ crit.weights[0][e] + crit.biases[0][e])
        y = x @ crit.weights[1][e] + crit.biases[1][e]
        torch.testing.assert_close(out[e // c, e % c], y)
    # per-signal actions and a precomputed state part give the same atoms
    feat = crit.obs_features(obs)
    torch.testing.assert_close(crit(None, act.expand(s, 10, act_dim).contiguous(), feat), out)
    act_s = torch.randn(s, 10, act_dim)
    out_s = crit(obs, act_s)
    for k in range(s):
        torch.testing.assert_close(out_s[k], crit(obs, act_s[k])[k])


def test_critic_layer_norm_normalises_every_hidden_layer_before_its_relu():
    """SDACConfig.critic_layer_norm: h = ReLU((x − mean x)/std x) over each layer's units."""
    torch.manual_seed(2)
    s, c, m, obs_dim, act_dim, h = 2, 2, 5, 6, 2, (32, 32)
    crit = QuantileCritics(obs_dim, act_dim, s, c, m, h, layer_norm=True)
    plain = QuantileCritics(obs_dim, act_dim, s, c, m, h)
    plain.load_state_dict(crit.state_dict())           # the same weights, no extra parameters
    obs, act = torch.randn(10, obs_dim), torch.randn(10, act_dim)
    out = crit(obs, act)

    def norm(x):
        return (x - x.mean(-1, keepdim=True)) / torch.sqrt(x.var(-1, unbiased=False,
                                                                 keepdim=True) + 1e-5)
    w_in = torch.cat([crit.w_obs, crit.w_act]).view(obs_dim + act_dim, s * c, h[0])
    for e in range(s * c):
        x = torch.relu(norm(torch.cat([obs, act], 1) @ w_in[:, e] + crit.b_in[e]))
        x = torch.relu(norm(x @ crit.weights[0][e] + crit.biases[0][e]))
        y = x @ crit.weights[1][e] + crit.biases[1][e]
        torch.testing.assert_close(out[e // c, e % c], y)
    assert not torch.allclose(out, plain(obs, act))
    # a second layer driven dead by its biases stays about half live with the norm
    with torch.no_grad():
        for net in (crit, plain):
            net.biases[0].sub_(50.0)
    obs = torch.randn(200, obs_dim)
    act = torch.randn(200, act_dim, requires_grad=True)
    (g_plain,) = torch.autograd.grad(plain(obs, act)[1].sum(), act)
    (g_norm,) = torch.autograd.grad(crit(obs, act)[1].sum(), act)
    assert float(g_plain.abs().max()) == 0.0              # constant in a: no action gradient
    assert bool((g_norm.norm(dim=1) > 0).all())


def test_quantile_loss_matches_brute_force_pinball():
    torch.manual_seed(2)
    s, c, n, m, m2 = 2, 2, 9, 5, 7
    pred = torch.randn(s, c, n, m, requires_grad=True)
    target = torch.sort(torch.randn(s, n, m2), -1).values
    taus = quantile_taus(m)
    loss = quantile_regression_loss(pred, target, taus)
    u = target[:, None, :, None, :] - pred[..., None]                  # y_j − θ_i
    brute = (u * (taus[:, None] - (u < 0).float())).mean(-1).sum(-1).mean(-1).sum(1)
    torch.testing.assert_close(loss, brute)
    g1 = torch.autograd.grad(loss.sum(), pred)[0]
    g2 = torch.autograd.grad(brute.sum(), pred)[0]
    torch.testing.assert_close(g1, g2)
    # minimised by the target quantiles: one atom per τ fits a 1-atom-per-τ target exactly
    fit = torch.zeros(1, 1, 1, 4, requires_grad=True)
    tgt = torch.tensor([[[-3.0, -1.0, 2.0, 5.0]]])
    opt = torch.optim.SGD([fit], lr=0.5)
    for _ in range(400):
        opt.zero_grad()
        quantile_regression_loss(fit, tgt, quantile_taus(4)).sum().backward()
        opt.step()
    torch.testing.assert_close(fit.detach().view(-1), tgt.view(-1), atol=0.2, rtol=0)
