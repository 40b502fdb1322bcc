"""TD(λ) target distribution (supplement Algorithm 1): vectorised vs literal, limits, A.5 toy."""
import numpy as np
import pytest
import torch

from sdac_ros.agent.td_lambda import (td_lambda_returns, td_lambda_returns_reference,
                                      td_lambda_targets, td_lambda_targets_reference)

torch.set_num_threads(1)


def random_batch(seed, b=5, length=9, s=3, a=8, p_term=0.1, p_trunc=0.1):
    g = torch.Generator().manual_seed(seed)
    r = torch.randn(b, length, s, generator=g, dtype=torch.float64)
    z = torch.randn(b, length, s, a, generator=g, dtype=torch.float64) * 3
    rho = torch.rand(b, length, generator=g, dtype=torch.float64) * 2.5
    term = torch.rand(b, length, generator=g) < p_term
    trunc = (torch.rand(b, length, generator=g) < p_trunc) & ~term
    return r, z, rho, term, term | trunc


@pytest.mark.parametrize('lam', [0.0, 0.5, 0.97, 1.0])
@pytest.mark.parametrize('m_out', [None, 5, 13])
def test_vectorised_matches_reference(lam, m_out):
    r, z, rho, term, done = random_batch(int(lam * 100) + (m_out or 0))
    assert term.any() and (done & ~term).any()        # both kinds of episode end occur
    fast = td_lambda_targets(r, z, rho, term, done, 0.99, lam, m_out)
    ref = td_lambda_targets_reference(r.numpy(), z.numpy(), rho.numpy(), term.numpy(),
                                      done.numpy(), 0.99, lam, m_out)
    np.testing.assert_allclose(fast.numpy(), ref, rtol=0, atol=1e-12)
    # the projections are quantile atoms: sorted along the atom axis
    assert bool((fast[..., 1:] >= fast[..., :-1]).all())


def test_hand_computed_two_steps():
    """L = 2, two atoms, λ = 0.5, γ = 0.5, M' = 4, worked out by hand."""
    r = torch.tensor([[[1.0], [2.0]]], dtype=torch.float64)                # (1, 2, 1)
    z = torch.tensor([[[[0.0, 4.0]], [[2.0, 6.0]]]], dtype=torch.float64)  # (1, 2, 1, 2)
    rho = torch.ones(1, 2, dtype=torch.float64)
    no = torch.zeros(1, 2, dtype=torch.bool)
    out = td_lambda_targets(r, z, rho, no, no, 0.5, 0.5, 4)[0, :, 0]
    # t = 1: Ẑ¹ = 2 + 0.5·[2, 6] = [3, 5] → quantiles [3, 3, 5, 5]
    np.testing.assert_allclose(out[1].numpy(), [3, 3, 5, 5])
    # t = 0: Ẑ¹ = [1, 3] (w 0.25 each), Ẑ^tot = 1 + 0.5·[3, 3, 5, 5] (w_tot = 0.5, 0.125 each)
    # sorted: 1 (.25) 2.5 2.5 (.125, .125) 3 (.25) 3.5 3.5 → CDF .25 .375 .5 .75 .875 1
    np.testing.assert_allclose(out[0].numpy(), [1.0, 2.5, 3.0, 3.5])
    # an episode end at t = 0 cuts the trace (w_tot = 0): quantiles of Ẑ¹ alone
    cut = torch.tensor([[True, False]])
    out_cut = td_lambda_targets(r, z, rho, no, cut, 0.5, 0.5, 4)[0, 0, 0]
    np.testing.assert_allclose(out_cut.numpy(), [1, 1, 3, 3])
    # a termination at t = 0 also stops the bootstrap: Ẑ¹ = r = 1
    out_term = td_lambda_targets(r, z, rho, cut, cut, 0.5, 0.5, 4)[0, 0, 0]
    np.testing.assert_allclose(out_term.numpy(), [1, 1, 1, 1])
    # ρ_1 = 0 cuts the trace as well
    rho0 = torch.tensor([[1.0, 0.0]], dtype=torch.float64)
    np.testing.assert_allclose(td_lambda_targets(r, z, rho0, no, no, 0.5, 0.5, 4)[0, 0, 0],
                               [1, 1, 3, 3])


def test_truncation_bootstraps_but_cuts_trace():
    r, z, rho, _, _ = random_batch(3, b=2, length=6, s=1, a=4, p_term=0, p_trunc=0)
    no = torch.zeros(2, 6, dtype=torch.bool)
    trunc = no.clone()
    trunc[:, 2] = True
    out = td_lambda_targets(r, z, rho, no, trunc, 0.9, 0.8)
    # at the truncated step the target is the one-step target, bootstrapped from Z(s_{t+1})
    one_step = torch.sort(r[:, 2, :, None] + 0.9 * z[:, 2], dim=-1).values
    torch.testing.assert_close(out[:, 2], one_step)
    # the steps after the cut do not depend on what happened before it
    r2 = r.clone()
    r2[:, :3] += 100.0
    out2 = td_lambda_targets(r2, z, rho, no, trunc, 0.9, 0.8)
    torch.testing.assert_close(out[:, 3:], out2[:, 3:])


def test_lambda_zero_is_one_step_target():
    r, z, rho, term, done = random_batch(7, a=10)
    out = td_lambda_targets(r, z, rho, term, done, 0.97, 0.0)
    keep = (~term).double()[..., None, None]
    one_step = torch.sort(r[..., None] + keep * 0.97 * z, dim=-1).values
    torch.testing.assert_close(out, one_step, rtol=0, atol=1e-12)


def test_degenerate_atoms_give_rho_weighted_lambda_return():
    """All atoms equal and deterministic rewards: the target mean is the λ-return."""
    b, length, m = 4, 12, 2000
    r, z, rho, term, done = random_batch(11, b=b, length=length, s=2, a=1)
    z = z.expand(b, length, 2, m).contiguous()           # degenerate Z: m equal atoms
    for lam in (0.5, 0.9, 0.97):
        out = td_lambda_targets(r, z, rho, term, done, 0.95, lam)
        ret = td_lambda_returns(r, z[..., 0], rho, term, done, 0.95, lam)
        ref = td_lambda_returns_reference(r.numpy(), z[..., 0].numpy(), rho.numpy(),
                                          term.numpy(), done.numpy(), 0.95, lam)
        np.testing.assert_allclose(ret.numpy(), ref, atol=1e-12)
        # quantile projection error: at most (range of the returns)/M' per step, compounded
        span = float(ret.max() - ret.min()) + 1.0
        np.testing.assert_allclose(out.mean(-1).numpy(), ref, atol=30 * span / m)


def test_lambda_one_is_monte_carlo_return_when_on_policy():
    """λ = 1, ρ = 1: the target mean is the discounted return bootstrapped at the end."""
    b, length = 3, 10
    r, z, _, _, _ = random_batch(5, b=b, length=length, s=1, a=1)
    rho = torch.ones(b, length, dtype=torch.float64)
    no = torch.zeros(b, length, dtype=torch.bool)
    ret = td_lambda_returns(r, z[..., 0], rho, no, no, 0.9, 1.0)
    g = r[:, -1, 0] + 0.9 * z[:, -1, 0, 0]
    for t in range(length - 1, -1, -1):
        if t < length - 1:
            g = r[:, t, 0] + 0.9 * g
        torch.testing.assert_close(ret[:, t, 0], g)


def test_bad_shapes_raise():
    r, z, rho, term, done = random_batch(1)
    with pytest.raises(ValueError, match='next_atoms'):
        td_lambda_targets(r, z[:, :-1], rho, term, done, 0.99, 0.9)
    with pytest.raises(ValueError, match='rho'):
        td_lambda_targets(r, z, rho[:, :-1], term, done, 0.99, 0.9)
    with pytest.raises(ValueError, match='lambda'):
        td_lambda_targets(r, z, rho, term, done, 0.99, 1.5)
    with pytest.raises(ValueError, match='rewards'):
        td_lambda_targets(r[..., 0], z, rho, term, done, 0.99, 0.9)


# --- supplement A.5: two-state toy, λ = 0.9 beats λ = 0 --------------------------------------
def _toy_error(lam, iterations=25, seed=0):
    """Fitted quantile iteration on the two-state chain of supplement A.5; W1 to the truth."""
    gamma, m = 0.99, 50
    mean = np.array([-0.5, 0.5])          # r(s1) ~ N(−0.5, 2²), r(s2) ~ N(0.5, 3²)
    std = np.array([2.0, 3.0])
    rng = np.random.default_rng(seed)
    # true return quantiles by Monte Carlo (next state uniform, independent of everything)
    n_mc, horizon = 20000, 700
    states = rng.integers(0, 2, (n_mc, horizon))
    states[:, 0] = np.arange(n_mc) % 2
    rew = rng.normal(mean[states], std[states])
    ret = (rew * gamma ** np.arange(horizon)).sum(1)
    taus = (np.arange(m) + 0.5) / m
    truth = np.stack([np.quantile(ret[states[:, 0] == s], taus) for s in (0, 1)])
    theta = np.zeros((2, m))              # tabular quantile critic per state
    b, length = 64, 100
    for _ in range(iterations):
        st = rng.integers(0, 2, (b, length + 1))
        r = torch.tensor(rng.normal(mean[st[:, :-1]], std[st[:, :-1]]))[..., None]  # (B, L, 1)
        z_next = torch.tensor(theta[st[:, 1:]])[:, :, None, :]                     # (B, L, 1, M)
        ones = torch.ones(b, length, dtype=torch.float64)
        no = torch.zeros(b, length, dtype=torch.bool)
        tgt = td_lambda_targets(r, z_next, ones, no, no, gamma, lam)[:, :, 0].numpy()
        # exact quantile-regression fit: the τ_i-quantiles of all targets at each state
        theta = np.stack([np.quantile(tgt[st[:, :-1] == s].reshape(-1), taus) for s in (0, 1)])
    return float(np.abs(theta - truth).mean())


def test_two_state_toy_lambda_090_beats_0():
    """Supplement Table 2: after 25 iterations, λ = 0.9 < λ = 0.5 < λ = 0 in W1 error."""
    err0, err5, err9 = _toy_error(0.0), _toy_error(0.5), _toy_error(0.9)
    assert err9 < err5 < err0, (err0, err5, err9)
    assert err9 < 0.5 * err0, (err0, err9)


def test_equal_weight_ties_are_not_biased_downwards():
    """λ = 0.5, ρ = 1 gives equal atom weights, so the CDF steps exactly at every τ_j; the
    projection must not always pick the lower atom (that drifts the mean down each step)."""
    b, length, a = 2, 40, 10
    g = torch.Generator().manual_seed(0)
    z = torch.randn(b, length, 1, a, generator=g, dtype=torch.float64)
    z = torch.sort(z, -1).values
    r = torch.zeros(b, length, 1, dtype=torch.float64)
    ones = torch.ones(b, length, dtype=torch.float64)
    no = torch.zeros(b, length, dtype=torch.bool)
    out = td_lambda_targets(r, z, ones, no, no, 1.0, 0.5)
    # γ = 1, r = 0: every target is a mixture of the Z' atoms; the means must not drift
    drift = (out.mean(-1) - z.mean(-1)).mean()
    assert abs(float(drift)) < 0.1 * float(z.std())



def _both_loops(r, z, rho, term, done, lam, m_out):
    return (td_lambda_targets(r, z, rho, term, done, 0.99, lam, m_out, loop='numpy'),
            td_lambda_targets(r, z, rho, term, done, 0.99, lam, m_out, loop='torch'))


@pytest.mark.parametrize('lam', [0.0, 0.5, 0.97, 1.0])
def test_numpy_and_torch_loops_agree(lam):
    """The CPU loop (numpy argsort + a histogram read-off) and the torch loop (sort +
    searchsorted, what a GPU runs) are the same recursion: equal in float64, ties included
    (λ = 0.5, ρ = 1 puts CDF steps exactly on the τ_j), and within float32 rounding of the
    float64 reference in float32."""
    r, z, rho, term, done = random_batch(7 + int(10 * lam), b=6, length=30, s=4, a=12)
    for m_out in (12, 25):
        cpu, other = _both_loops(r, z, rho, term, done, lam, m_out)
        np.testing.assert_array_equal(cpu.numpy(), other.numpy())
    ones = torch.ones_like(rho)
    cpu, other = _both_loops(r, z, ones, term, done, 0.5, 12)
    np.testing.assert_array_equal(cpu.numpy(), other.numpy())
    cpu, other = _both_loops(r.float(), z.float(), rho.float(), term, done, lam, 25)
    assert cpu.dtype == other.dtype == torch.float32
    ref = td_lambda_targets_reference(r.numpy(), z.numpy(), rho.numpy(), term.numpy(),
                                      done.numpy(), 0.99, lam, 25)
    # a CDF within float32 rounding of a tie level may pick the neighbouring atom in
    # either loop, rarely (about 1 target atom in 1000 here)
    for out in (cpu, other):
        close = np.isclose(out.numpy(), ref, rtol=0, atol=1e-4)
        assert close.mean() > 0.995, close.mean()
    with pytest.raises(ValueError, match='loop'):
        td_lambda_targets(r, z, rho, term, done, 0.99, lam, loop='numba')
