"""Tests of sdac_ros.agent.trust_region: CG, Fisher-vector products, the policy-step dual,
the line search and bad input. Every reference is computed independently (torch.linalg.solve,
torch.autograd.functional.hessian, scipy.optimize SLSQP on the primal problem)."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import List

import numpy as np
import pytest
import torch
from scipy.optimize import minimize
from torch import nn
from torch.nn.utils import parameters_to_vector, vector_to_parameters

import qp_reference

from sdac_ros.agent import trust_region as tr
from sdac_ros.agent.trust_region import (
    conjugate_gradient,
    fisher_vector_product,
    line_search,
    policy_direction,
)

torch.set_num_threads(1)


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------

def random_spd(n: int, seed: int, cond: float = 50.0) -> torch.Tensor:
    """SPD matrix Q diag(λ) Qᵀ with eigenvalues spread over [1, cond], float64."""
    gen = torch.Generator().manual_seed(seed)
    Q, _ = torch.linalg.qr(torch.randn(n, n, generator=gen, dtype=torch.float64))
    lam = torch.logspace(0, math.log10(cond), n, dtype=torch.float64)
    return (Q * lam) @ Q.T


class TinyGaussianActor(nn.Module):
    """obs → tanh MLP → (mean, log σ): a pre-tanh diagonal Gaussian, as the SDAC actor."""

    def __init__(self, obs_dim: int = 3, act_dim: int = 2, hidden: int = 5,
                 state_std: bool = True) -> None:
        super().__init__()
        self.body = nn.Linear(obs_dim, hidden)
        self.mean = nn.Linear(hidden, act_dim)
        self.state_std = state_std
        if state_std:
            self.log_std = nn.Linear(hidden, act_dim)
        else:
            self.log_std_param = nn.Parameter(torch.full((act_dim,), -0.3))

    def dist_params(self, obs: torch.Tensor):
        h = torch.tanh(self.body(obs))
        mean = self.mean(h)
        if self.state_std:
            log_std = self.log_std(h).clamp(-4.0, 2.0)
        else:
            log_std = self.log_std_param.expand_as(mean)
        return mean, log_std


def gaussian_kl(mu0, ls0, mu1, ls1) -> torch.Tensor:
    """KL(N(μ0, σ0²) ‖ N(μ1, σ1²)) summed over action dims, averaged over states."""
    kl = ls1 - ls0 + (torch.exp(2 * ls0) + (mu0 - mu1) ** 2) / (2 * torch.exp(2 * ls1)) - 0.5
    return kl.sum(-1).mean()


def explicit_kl_hessian(actor: nn.Module, obs: torch.Tensor) -> torch.Tensor:
    """∇²_ψ mean KL(π_old‖π_ψ) at ψ = ψ_old, by double backward (autograd.functional.hessian)."""
    theta0 = parameters_to_vector(actor.parameters()).detach().clone()
    with torch.no_grad():
        mu0, ls0 = actor.dist_params(obs)
    names = [n for n, _ in actor.named_parameters()]
    shapes = [p.shape for _, p in actor.named_parameters()]
    sizes = [p.numel() for _, p in actor.named_parameters()]

    class Wrap(nn.Module):
        def __init__(self, a):
            super().__init__()
            self.a = a

        def forward(self, x):
            return self.a.dist_params(x)

    wrap = Wrap(actor)

    def kl_of(theta: torch.Tensor) -> torch.Tensor:
        parts = torch.split(theta, sizes)
        params = {'a.' + n: p.reshape(s) for n, p, s in zip(names, parts, shapes)}
        mu, ls = torch.func.functional_call(wrap, params, (obs,))
        return gaussian_kl(mu0, ls0, mu, ls)

    return torch.autograd.functional.hessian(kl_of, theta0)


def explicit_hvp(H: torch.Tensor):
    return lambda V: H @ V


def scipy_trust_region(H, g, B, c, eps, seeds=6):
    """Reference: max gᵀx s.t. ½xᵀHx ≤ ε, Bᵀx + c ≤ 0 by SLSQP (multi-start), or None."""
    P = g.shape[0]
    cons = [{'type': 'ineq', 'fun': lambda x: eps - 0.5 * x @ H @ x, 'jac': lambda x: -H @ x}]
    for k in range(B.shape[1]):
        cons.append({'type': 'ineq', 'fun': lambda x, k=k: -(B[:, k] @ x + c[k]),
                     'jac': lambda x, k=k: -B[:, k]})
    best = None
    for s in range(seeds):
        x0 = np.random.default_rng(s).normal(size=P) * 0.01
        res = minimize(lambda x: -g @ x, x0, jac=lambda x: -g, constraints=cons,
                       method='SLSQP', options=dict(ftol=1e-15, maxiter=1000))
        viol = max(-con['fun'](res.x) for con in cons)
        if viol < 1e-9 and (best is None or -res.fun > best[1]):
            best = (res.x, -res.fun)
    return best


def scipy_min_norm(H, B, c):
    """Reference: min ½xᵀHx s.t. Bᵀx + c ≤ 0 (SLSQP, KKT-certified); returns (x, ½xᵀHx)."""
    x = qp_reference.scipy_min_norm(H, B, c)
    return x, 0.5 * x @ H @ x


def make_instance(P: int, K: int, seed: int, eps: float, u_low: float, u_high: float):
    """Random (H, g, B, F, d) with F_k − d_k = u_k·√(2ε b_kᵀH⁻¹b_k), u_k ~ U(u_low, u_high)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(P, P))
    H = A @ A.T / P + 0.3 * np.eye(P)
    g = rng.normal(size=P)
    B = rng.normal(size=(P, K))
    reach = np.sqrt(2 * eps * np.diag(B.T @ np.linalg.solve(H, B)))
    d = rng.normal(size=K)
    F = d + rng.uniform(u_low, u_high, size=K) * reach
    return H, g, B, F, d


# ---------------------------------------------------------------------------------------------
# conjugate gradient
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize('seed', [0, 1, 2])
def test_cg_single_rhs_matches_direct_solve(seed):
    A = random_spd(30, seed)
    b = torch.randn(30, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    x = conjugate_gradient(lambda p: A @ p, b, iters=200, tol=1e-28)
    x_ref = torch.linalg.solve(A, b)
    assert x.shape == b.shape
    torch.testing.assert_close(x, x_ref, rtol=1e-9, atol=1e-11)


def test_cg_batched_rhs_matches_solve_and_per_column_runs():
    A = random_spd(25, 7)
    b = torch.randn(25, 4, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    calls: List[tuple] = []

    def Avp(p):
        calls.append(tuple(p.shape))
        return A @ p

    x = conjugate_gradient(Avp, b, iters=200, tol=1e-28)
    torch.testing.assert_close(x, torch.linalg.solve(A, b), rtol=1e-9, atol=1e-11)
    assert all(s == (25, 4) for s in calls)          # one batched product per iteration
    # Truncated at 5 iterations (far from converged) each column must equal its own
    # single-RHS CG: per-column α, β (a shared step size would mix the columns).
    x5 = conjugate_gradient(lambda p: A @ p, b, iters=5)
    for j in range(4):
        xj = conjugate_gradient(lambda p: A @ p, b[:, j], iters=5)
        torch.testing.assert_close(x5[:, j], xj, rtol=1e-12, atol=1e-12)
    assert (x5 - torch.linalg.solve(A, b)).abs().max() > 1e-3  # truly truncated


def test_cg_converges_in_n_iterations():
    n = 8
    A = random_spd(n, 11, cond=20.0)
    b = torch.randn(n, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    x_ref = torch.linalg.solve(A, b)
    err = [float((conjugate_gradient(lambda p: A @ p, b, iters=k, tol=0.0) - x_ref).norm())
           for k in (n // 2, n)]
    assert err[1] < 1e-9 * float(x_ref.norm())       # exact after n steps (Krylov space full)
    assert err[0] > 1e-4 * float(x_ref.norm())       # …but not before


def test_cg_zero_and_early_converging_columns_give_no_nan():
    A = random_spd(10, 5)
    evals, evecs = torch.linalg.eigh(A)
    b = torch.stack([torch.zeros(10, dtype=torch.float64),      # zero right-hand side
                     evecs[:, 0],                               # converges in one step
                     torch.randn(10, generator=torch.Generator().manual_seed(0),
                                 dtype=torch.float64)], dim=1)
    x = conjugate_gradient(lambda p: A @ p, b, iters=30, tol=1e-24)
    assert torch.isfinite(x).all()
    assert torch.equal(x[:, 0], torch.zeros(10, dtype=torch.float64))
    torch.testing.assert_close(x[:, 1], evecs[:, 0] / evals[0], rtol=1e-10, atol=1e-12)
    torch.testing.assert_close(x[:, 2], torch.linalg.solve(A, b[:, 2]), rtol=1e-8, atol=1e-10)
    # all columns converged → CG stops calling Avp
    count = [0]

    def Avp(p):
        count[0] += 1
        return A @ p

    conjugate_gradient(Avp, b[:, :2], iters=30, tol=1e-24)
    assert count[0] == 1


# ---------------------------------------------------------------------------------------------
# Fisher-vector products
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize('state_std', [True, False])
def test_fvp_matches_explicit_kl_hessian(state_std):
    torch.manual_seed(0)
    actor = TinyGaussianActor(state_std=state_std).double()
    obs = torch.randn(40, 3, dtype=torch.float64)
    H = explicit_kl_hessian(actor, obs)                        # (P, P) by double backward
    P = H.shape[0]
    damping = 0.05
    hvp = fisher_vector_product(actor, obs, damping)
    V = torch.randn(P, 3, dtype=torch.float64)
    torch.testing.assert_close(hvp(V), H @ V + damping * V, rtol=1e-9, atol=1e-10)
    v = torch.randn(P, dtype=torch.float64)
    torch.testing.assert_close(hvp(v), H @ v + damping * v, rtol=1e-9, atol=1e-10)
    # The whole matrix: R = P columns in one call, symmetric and PSD like a Fisher.
    Hf = hvp(torch.eye(P, dtype=torch.float64)) - damping * torch.eye(P, dtype=torch.float64)
    torch.testing.assert_close(Hf, H, rtol=1e-9, atol=1e-10)
    assert float(torch.linalg.eigvalsh(0.5 * (Hf + Hf.T))[0]) > -1e-10
    assert float(H.abs().max()) > 1e-2                         # not trivially zero


def test_fvp_subsample_uses_drawn_states_only():
    torch.manual_seed(1)
    actor = TinyGaussianActor().double()
    obs = torch.randn(50, 3, dtype=torch.float64)
    hvp = fisher_vector_product(actor, obs, 0.0, subsample=12,
                                generator=torch.Generator().manual_seed(4))
    assert hvp.indices.numel() == 12 and hvp.indices.unique().numel() == 12
    H_sub = explicit_kl_hessian(actor, obs[hvp.indices])
    H_all = explicit_kl_hessian(actor, obs)
    V = torch.randn(H_sub.shape[0], 2, dtype=torch.float64)
    torch.testing.assert_close(hvp(V), H_sub @ V, rtol=1e-9, atol=1e-10)
    assert float((H_sub - H_all).abs().max()) > 1e-4           # really a different estimate
    again = fisher_vector_product(actor, obs, 0.0, subsample=12,
                                  generator=torch.Generator().manual_seed(4))
    assert torch.equal(again.indices, hvp.indices)             # reproducible draw
    other = fisher_vector_product(actor, obs, 0.0, subsample=12,
                                  generator=torch.Generator().manual_seed(5))
    assert not torch.equal(other.indices, hvp.indices)         # random, not the first 12
    frac = fisher_vector_product(actor, obs, 0.0, subsample=0.2,
                                 generator=torch.Generator().manual_seed(0))
    assert frac.indices.numel() == 10
    assert fisher_vector_product(actor, obs, 0.0, subsample=1.0).indices.numel() == 50


@pytest.mark.parametrize('bad', [0, 0.0, 1.5, -0.1, -3, True])
def test_fvp_bad_subsample_raises(bad):
    actor = TinyGaussianActor()
    with pytest.raises(ValueError, match='subsample'):
        fisher_vector_product(actor, torch.randn(10, 3), 0.01, subsample=bad)


def test_fvp_bad_damping_and_shape_raise():
    actor = TinyGaussianActor()
    with pytest.raises(ValueError, match='damping'):
        fisher_vector_product(actor, torch.randn(10, 3), -1.0)
    hvp = fisher_vector_product(actor, torch.randn(10, 3), 0.01)
    with pytest.raises(ValueError, match='P ='):
        hvp(torch.randn(hvp.num_params + 1))


def test_fvp_leaves_actor_gradients_untouched():
    actor = TinyGaussianActor()
    hvp = fisher_vector_product(actor, torch.randn(10, 3), 0.01)
    hvp(torch.randn(hvp.num_params, 2))
    assert all(p.grad is None for p in actor.parameters())


# ---------------------------------------------------------------------------------------------
# policy_direction: the trust-region dual against SciPy on the primal
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize('K', [1, 2, 3])
@pytest.mark.parametrize('seed', range(4))
def test_policy_direction_feasible_matches_scipy_primal(K, seed):
    eps = 0.02
    # constraints from well satisfied to mildly violated: feasible, often active
    H, g, B, F, d = make_instance(6, K, 100 * K + seed, eps, -0.6, 0.45)
    step = policy_direction(torch.tensor(g), torch.tensor(B), F, d, explicit_hvp(
        torch.tensor(H)), eps, zeta=0.01, cg_iters=6)
    assert step.kind == 'trust_region'
    ref = scipy_trust_region(H, g, B, step.c, eps)
    assert ref is not None
    x = step.direction.numpy()
    np.testing.assert_allclose(x, ref[0], rtol=1e-5, atol=1e-6)
    assert g @ x == pytest.approx(ref[1], rel=1e-7, abs=1e-9)
    # independent c: min(√(2ε b_kᵀH⁻¹b_k), F_k − d_k)
    c_ref = np.minimum(np.sqrt(2 * eps * np.diag(B.T @ np.linalg.solve(H, B))), F - d)
    np.testing.assert_allclose(step.c, c_ref, rtol=1e-10)
    # strong duality: the dual (12) at (λ*, ν*) equals the primal optimum
    if math.isfinite(step.nu) and np.all(np.isfinite(step.lam)):
        Hi = np.linalg.inv(H)
        qd, rd, Sd = g @ Hi @ g, B.T @ Hi @ g, B.T @ Hi @ B
        lam, nu = step.lam, step.nu
        dual = -(qd - 2 * rd @ lam + lam @ Sd @ lam) / (2 * nu) + lam @ step.c - nu * eps
        assert dual == pytest.approx(-ref[1], rel=1e-6)
        assert np.all(lam >= -1e-12) and nu > 0


def test_policy_direction_covers_active_faces():
    """Across the feasible instances above, some steps must have active constraints."""
    faces = []
    for K in (1, 2, 3):
        for seed in range(4):
            H, g, B, F, d = make_instance(6, K, 100 * K + seed, 0.02, -0.6, 0.45)
            step = policy_direction(torch.tensor(g), torch.tensor(B), F, d,
                                    explicit_hvp(torch.tensor(H)), 0.02, 0.01, cg_iters=6)
            faces.append(step.info['face'])
    assert any(len(f) >= 1 for f in faces) and any(len(f) == 0 for f in faces)
    assert any(len(f) >= 2 for f in faces)


def test_policy_direction_inactive_constraints_closed_form():
    H, g, B, F, d = make_instance(5, 2, 9, 0.01, -5.0, -4.0)     # far inside the limits
    Ht = torch.tensor(H)
    step = policy_direction(torch.tensor(g), torch.tensor(B), F, d, explicit_hvp(Ht), 0.01,
                            0.0, cg_iters=5)
    Hig = np.linalg.solve(H, g)
    np.testing.assert_allclose(step.direction.numpy(), np.sqrt(2 * 0.01 / (g @ Hig)) * Hig,
                               rtol=1e-9)
    assert step.kind == 'trust_region' and np.all(step.lam == 0)
    x = step.direction.numpy()
    assert 0.5 * x @ H @ x == pytest.approx(0.01, rel=1e-9)      # on the region's boundary


@pytest.mark.parametrize('K', [1, 2, 3])
@pytest.mark.parametrize('seed', range(3))
def test_policy_direction_infeasible_is_gradient_integration(K, seed):
    eps, zeta = 0.02, 0.05
    H, g, B, F, d = make_instance(6, K, 7 * K + seed, eps, 1.5, 3.0)  # all badly violated
    step = policy_direction(torch.tensor(g), torch.tensor(B), F, d,
                            explicit_hvp(torch.tensor(H)), eps, zeta, cg_iters=6)
    assert step.kind == 'recovery'
    # independent infeasibility check: the smallest step meeting the linearised constraints
    # (c without slack) leaves the trust region (K = 1: c is capped, the constraint is tangent
    # and the feasible set a single point, which counts as infeasible within the 1e-3 margin)
    c_tr = np.minimum(np.sqrt(2 * eps * np.diag(B.T @ np.linalg.solve(H, B))), F - d)
    _, min_kl = scipy_min_norm(H, B, c_tr)
    assert min_kl > eps if K > 1 else min_kl == pytest.approx(eps, rel=1e-6)
    # gradient integration (eq. 1) by SciPy, then scaled by min(1, √(2ε)/‖b_t‖)
    c_rec = np.minimum(np.sqrt(2 * eps * np.diag(B.T @ np.linalg.solve(H, B))), F - d + zeta)
    np.testing.assert_allclose(step.c, c_rec, rtol=1e-10)
    x_t, _ = scipy_min_norm(H, B, c_rec)
    x_ref = min(1.0, np.sqrt(2 * eps) / np.sqrt(x_t @ H @ x_t)) * x_t
    np.testing.assert_allclose(step.direction.numpy(), x_ref, rtol=1e-5, atol=1e-7)
    x = step.direction.numpy()
    assert 0.5 * x @ H @ x <= eps * (1 + 1e-9)
    assert np.all(B.T @ x < 0)                  # every (violated) constraint decreases


def test_policy_direction_infeasible_slack_matters():
    """Two obtuse, mildly violated constraints: infeasible although F_k − d_k < reach, so
    the recovery offsets c_k = F_k − d_k + ζ depend on ζ (eq. 1)."""
    eps, P = 0.02, 4
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(P, P)))
    H = Q @ np.diag([1.0, 2.0, 0.5, 1.5]) @ Q.T
    B = Q @ np.array([[1.0, -1.0], [0.0, 0.3], [0.0, 0.0], [0.0, 0.0]])
    reach = np.sqrt(2 * eps * np.diag(B.T @ np.linalg.solve(H, B)))
    d = np.array([0.1, -0.2])
    F = d + 0.5 * reach
    zeta = 0.2 * reach.min()
    g = rng.normal(size=P)
    step = policy_direction(torch.tensor(g), torch.tensor(B), F, d,
                            explicit_hvp(torch.tensor(H)), eps, zeta, cg_iters=P)
    assert step.kind == 'recovery'
    c_rec = np.minimum(reach, F - d + zeta)
    assert np.all(c_rec < reach)                     # the slack term is the active one
    np.testing.assert_allclose(step.c, c_rec, rtol=1e-10)
    x_t, _ = scipy_min_norm(H, B, c_rec)
    x_ref = min(1.0, np.sqrt(2 * eps) / np.sqrt(x_t @ H @ x_t)) * x_t
    np.testing.assert_allclose(step.direction.numpy(), x_ref, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize('seed', range(3))
def test_policy_direction_reach_fraction_keeps_the_objective(seed):
    """One badly violated constraint: at ρ = 1 (paper) it is tangent to the region and the
    step is gradient integration, which ignores g; at ρ = 0.5 the problem is feasible, the
    step is SLSQP's trust-region optimum for c = min(0.5·reach, F − d), lowers F by half the
    reach at first order and gains more of J than the recovery step (which lies in the same
    feasible set)."""
    eps = 0.02
    H, g, B, F, d = make_instance(6, 1, 300 + seed, eps, 1.5, 3.0)
    args = (torch.tensor(g), torch.tensor(B), F, d, explicit_hvp(torch.tensor(H)), eps, 0.01)
    recovery = policy_direction(*args, cg_iters=6)
    assert recovery.kind == 'recovery'
    step = policy_direction(*args, cg_iters=6, reach_fraction=0.5)
    assert step.kind == 'trust_region'
    reach = np.sqrt(2 * eps * np.diag(B.T @ np.linalg.solve(H, B)))
    np.testing.assert_allclose(step.c, 0.5 * reach, rtol=1e-10)
    ref = scipy_trust_region(H, g, B, step.c, eps)
    assert ref is not None
    x = step.direction.numpy()
    np.testing.assert_allclose(x, ref[0], rtol=1e-5, atol=1e-6)
    assert B[:, 0] @ x <= -0.5 * reach[0] * (1 - 1e-6)
    assert g @ x > g @ recovery.direction.numpy() + 1e-6
    with pytest.raises(ValueError, match='reach_fraction'):
        policy_direction(*args, reach_fraction=0.0)


def test_policy_direction_float32_fisher_end_to_end():
    """With the real FVP (float32 actor) the step meets the quadratic model's constraints."""
    torch.manual_seed(3)
    actor = TinyGaussianActor(obs_dim=4, act_dim=2, hidden=16)
    obs = torch.randn(128, 4)
    hvp = fisher_vector_product(actor, obs, damping=0.01)
    P = hvp.num_params
    g, B = torch.randn(P), torch.randn(P, 3)
    step = policy_direction(g, B, np.array([0.1, -1.0, 0.0]), np.zeros(3), hvp, 0.01, 0.01,
                            cg_iters=10)
    assert step.direction.dtype == torch.float32 and torch.isfinite(step.direction).all()
    x = step.direction
    # ½xᵀ(H + δI)x ≈ ε (the CG is inexact after 10 iterations, allow a few %)
    assert float(0.5 * x @ hvp(x)) == pytest.approx(0.01, rel=0.05)


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize('eps', [0.0, -0.01, float('nan'), float('inf')])
def test_nonpositive_eps_raises(eps):
    H, g, B, F, d = make_instance(4, 1, 0, 0.01, -1, 1)
    with pytest.raises(ValueError, match='eps'):
        policy_direction(torch.tensor(g), torch.tensor(B), F, d, explicit_hvp(torch.tensor(H)),
                         eps, 0.01)
    with pytest.raises(ValueError, match='eps'):
        tr.gradient_integration(torch.tensor(B), F, d, explicit_hvp(torch.tensor(H)), eps, 0.0)
    with pytest.raises(ValueError, match='eps'):
        line_search(torch.zeros(4), torch.zeros(4), lambda p: (0.0, [0.0], 0.0), 0.0, [0.0],
                    [0.0], 'trust_region', eps)


def test_bad_shapes_and_limits_raise():
    H, g, B, F, d = make_instance(4, 2, 0, 0.01, -1, 1)
    hvp = explicit_hvp(torch.tensor(H))
    with pytest.raises(ValueError, match='B must be'):
        policy_direction(torch.tensor(g), torch.tensor(B[:3]), F, d, hvp, 0.01, 0.0)
    with pytest.raises(ValueError, match='F and d'):
        policy_direction(torch.tensor(g), torch.tensor(B), F[:1], d, hvp, 0.01, 0.0)
    with pytest.raises(ValueError, match='limits d'):
        policy_direction(torch.tensor(g), torch.tensor(B), F, np.array([0.0, np.nan]), hvp,
                         0.01, 0.0)
    with pytest.raises(ValueError, match='zeta'):
        policy_direction(torch.tensor(g), torch.tensor(B), F, d, hvp, 0.01, -1.0)


@pytest.mark.parametrize('where', ['g', 'B', 'F'])
def test_nan_input_gives_no_step_with_warning(where):
    """Documented behaviour: non-finite g, B or F → kind 'none', zero step, RuntimeWarning."""
    H, g, B, F, d = make_instance(4, 2, 1, 0.01, -1, 1)
    g, B, F = g.copy(), B.copy(), F.copy()
    {'g': g, 'B': B, 'F': F}[where].flat[1] = np.nan
    with pytest.warns(RuntimeWarning, match='non-finite'):
        step = policy_direction(torch.tensor(g), torch.tensor(B), F, d,
                                explicit_hvp(torch.tensor(H)), 0.01, 0.0)
    assert step.kind == 'none'
    assert torch.equal(step.direction, torch.zeros(4, dtype=torch.float64))


def test_nan_from_fisher_gives_no_step_with_warning():
    H, g, B, F, d = make_instance(4, 1, 1, 0.01, -1, 1)
    with pytest.warns(RuntimeWarning, match='non-finite'):
        step = policy_direction(torch.tensor(g), torch.tensor(B), F, d,
                                lambda V: torch.full_like(V, float('nan')), 0.01, 0.0)
    assert step.kind == 'none' and torch.isfinite(step.direction).all()


class _FailingOSQP:
    """Stand-in for osqp.OSQP whose solve never converges."""

    def setup(self, P, q, A, l, u, **settings):
        self.n = q.shape[0]

    def solve(self, raise_error=None):
        return SimpleNamespace(x=np.full(self.n, np.nan),
                               info=SimpleNamespace(status='maximum iterations reached',
                                                    status_val=7))


def test_osqp_failure_falls_back_with_warning(monkeypatch):
    eps = 0.02
    H, g, B, F, d = make_instance(6, 3, 5, eps, -1.0, -0.5)
    F = F.copy()
    F[1] = d[1] + 3.0 * np.sqrt(2 * eps * (B[:, 1] @ np.linalg.solve(H, B[:, 1])))  # violated
    monkeypatch.setattr(tr.osqp, 'OSQP', _FailingOSQP)
    with pytest.warns(RuntimeWarning, match='OSQP'):
        step = policy_direction(torch.tensor(g), torch.tensor(B), F, d,
                                explicit_hvp(torch.tensor(H)), eps, 0.01, cg_iters=6)
    assert step.kind in ('recovery', 'none')
    x = step.direction.numpy()
    assert np.all(np.isfinite(x))
    assert step.kind == 'recovery' and 'fallback' in step.info
    assert B[:, 1] @ x < 0                            # the violated constraint decreases
    assert 0.5 * x @ H @ x <= eps * (1 + 1e-9)        # and the step stays in the region


# ---------------------------------------------------------------------------------------------
# line search
# ---------------------------------------------------------------------------------------------

def test_line_search_cap_is_honoured():
    fractions: List[float] = []
    params0, direction = torch.zeros(3), torch.ones(3)

    def evaluate(p):
        fractions.append(float(p[0]))
        return -1.0, np.zeros(1), 0.0            # J always drops → always rejected

    res = line_search(params0, direction, evaluate, 0.0, np.zeros(1), np.array([-1.0]),
                      'trust_region', 0.01, decay=0.8, max_iters=7)
    assert len(fractions) == 7
    np.testing.assert_allclose(fractions, 0.8 ** np.arange(7), rtol=1e-6)
    assert not res.accepted and res.step_fraction == 0.0 and res.n_backtracks == 7
    assert torch.equal(res.params, params0)


def test_line_search_accept_is_asked_once_on_the_first_passing_fraction():
    """`accept` (the simulated step check): asked once, on the first fraction that passes
    KL, J and F; False → no step (ψ₀, vetoed), True → that fraction is taken."""
    def evaluate(p):
        t = float(p[0])
        return t, np.zeros(1), 0.04 * t * t      # KL ≤ 1.5ε from the fourth try (0.8³)

    for verdict in (False, True):
        asked: List[float] = []

        def accept(p):
            asked.append(float(p[0]))
            return verdict
        res = line_search(torch.zeros(1), torch.ones(1), evaluate, 0.0, [0.0], [-1.0],
                          'trust_region', 0.01, accept=accept)
        assert asked == [pytest.approx(0.8 ** 3)]
        assert res.accepted is verdict and res.vetoed is (not verdict)
        if verdict:
            assert res.step_fraction == pytest.approx(0.8 ** 3) and res.kl > 0
        else:
            assert torch.equal(res.params, torch.zeros(1)) and res.step_fraction == 0.0
            assert res.kl == 0.0 and res.J == 0.0
    # never asked when no fraction passes the paper's tests
    res = line_search(torch.zeros(1), torch.ones(1), lambda p: (-1.0, np.zeros(1), 0.0),
                      0.0, [0.0], [-1.0], 'trust_region', 0.01,
                      accept=lambda p: pytest.fail('accept asked'))
    assert not res.accepted and not res.vetoed


def test_line_search_tests_kl_objective_and_constraint_budget():
    d0 = torch.zeros(1)

    def make_eval(kl_at_1, J_gain, F_rise):
        def evaluate(p):
            t = float(p[0])                      # step fraction (direction = 1)
            return J_gain * t, np.array([F_rise * t]), kl_at_1 * t * t
        return evaluate

    # KL 4ε at the full step → first fraction with KL ≤ 1.5ε is 0.8^3 (4·0.8^6 ≈ 1.05)
    res = line_search(d0, torch.ones(1), make_eval(0.04, 1.0, 0.0), 0.0, [0.0], [-1.0],
                      'trust_region', 0.01)
    assert res.accepted and res.n_backtracks == 3
    assert res.step_fraction == pytest.approx(0.8 ** 3) and res.kl <= 0.015
    # a constraint rising more than max(−c, 0) = 0.1 is rejected until the rise is ≤ 0.1
    res = line_search(d0, torch.ones(1), make_eval(0.0, 1.0, 0.2), 0.0, [0.0], [-0.1],
                      'trust_region', 0.01)
    assert res.accepted and res.F[0] <= 0.1 + 1e-12 and res.n_backtracks == 4
    # a dropping objective is accepted only when some constraint is violated
    res = line_search(d0, torch.ones(1), make_eval(0.0, -1.0, -0.1), 0.0, [0.0], [-0.1],
                      'trust_region', 0.01)
    assert not res.accepted
    res = line_search(d0, torch.ones(1), make_eval(0.0, -1.0, -0.1), 0.0, [0.0], [0.05],
                      'recovery', 0.01)
    assert res.accepted and res.n_backtracks == 0
    res = line_search(d0, torch.ones(1), make_eval(0.0, -1.0, -0.1), 0.0, [0.5], [-0.1],
                      'trust_region', 0.01, d=[0.2])
    assert res.accepted
    # a trust-region step with c_k > 0 (F_k > d_k, no d given) may lower J as well
    res = line_search(d0, torch.ones(1), make_eval(0.0, -1.0, -0.1), 0.0, [0.5], [0.05],
                      'trust_region', 0.01)
    assert res.accepted
    # kind 'none' evaluates nothing
    res = line_search(d0, torch.zeros(1), lambda p: pytest.fail('evaluated'), 0.0, [0.0],
                      [0.0], 'none', 0.01)
    assert not res.accepted and res.n_backtracks == 0


def test_line_search_real_step_on_gaussian_actor_keeps_kl():
    """Linear objective in the actor outputs; the accepted step has KL ≤ 1.5ε and raises J."""
    torch.manual_seed(0)
    actor = TinyGaussianActor(obs_dim=4, act_dim=2, hidden=16)
    obs = torch.randn(256, 4)
    w_mu, w_ls = torch.tensor([1.0, -0.5]), torch.tensor([0.3, 0.2])
    w_cost = torch.tensor([0.2, 1.0])
    eps = 0.005
    with torch.no_grad():
        mu0, ls0 = actor.dist_params(obs)

    def surrogates(a):
        mu, ls = a.dist_params(obs)
        J = (mu @ w_mu).mean() + (ls @ w_ls).mean()         # linear objective in (μ, log σ)
        F = (mu @ w_cost).mean().reshape(1)                  # one constraint surrogate
        return J, F, gaussian_kl(mu0, ls0, mu, ls)

    J0, F0, _ = surrogates(actor)
    params = list(actor.parameters())
    g = parameters_to_vector(torch.autograd.grad(J0, params, retain_graph=True))
    B = parameters_to_vector(torch.autograd.grad(F0[0], params, allow_unused=True,
                                                 materialize_grads=True)).unsqueeze(1)
    d = F0.detach().numpy() + 0.001                          # nearly active constraint
    hvp = fisher_vector_product(actor, obs, damping=1e-3)
    step = policy_direction(g, B, F0.detach().numpy(), d, hvp, eps, 0.001, cg_iters=10)
    assert step.kind == 'trust_region'
    params0 = parameters_to_vector(params).detach().clone()
    probe = TinyGaussianActor(obs_dim=4, act_dim=2, hidden=16)

    def evaluate(flat):
        vector_to_parameters(flat, probe.parameters())
        with torch.no_grad():
            J, F, kl = surrogates(probe)
        return float(J), F.numpy(), float(kl)

    res = line_search(params0, step.direction, evaluate, float(J0.detach()),
                      F0.detach().numpy(), step.c, step.kind, eps)
    assert res.accepted
    assert res.kl <= 1.5 * eps
    assert res.kl > 0.2 * eps                               # a real step, near the region
    assert res.J > float(J0.detach())
    assert res.F[0] - float(F0.detach()[0]) <= max(-step.c[0], 0.0) + 1e-7
    assert not torch.equal(res.params, params0)
