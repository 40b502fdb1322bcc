"""Tests of gradient integration (supplement A.1 eq. 1, A.2 toy) in
sdac_ros.agent.trust_region, against SciPy on the primal QP and against the naive method."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from qp_reference import scipy_min_norm

from sdac_ros.agent import trust_region as tr
from sdac_ros.agent.trust_region import (
    gradient_integration,
    min_norm_multipliers,
    policy_direction,
)

torch.set_num_threads(1)


def random_problem(P: int, K: int, seed: int):
    """Random SPD H (P, P), constraint gradients B (P, K)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(P, P))
    H = A @ A.T / P + 0.3 * np.eye(P)
    B = rng.normal(size=(P, K))
    return rng, H, B


# ---------------------------------------------------------------------------------------------
# the dual QP against SciPy on the primal
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize('K', [1, 2, 3])
@pytest.mark.parametrize('seed', range(5))
def test_dual_qp_matches_scipy_primal(K, seed):
    rng, H, B = random_problem(7, K, 10 * K + seed)
    c = rng.normal(size=K)                     # mix of active (c > 0) and slack constraints
    c[0] = abs(c[0]) + 0.1                     # at least one constraint must be pushed
    Hi = np.linalg.inv(H)
    S = B.T @ Hi @ B
    qp = min_norm_multipliers(S, c)
    assert qp.solved and np.all(qp.lam >= 0)
    x = -Hi @ B @ qp.lam                       # g_t = −H⁻¹Bλ*
    x_ref = scipy_min_norm(H, B, c)
    np.testing.assert_allclose(x, x_ref, rtol=1e-6, atol=1e-8)
    # strong duality: ½ g_tᵀHg_t = cᵀλ − ½λᵀSλ, and complementary slackness
    assert 0.5 * x @ H @ x == pytest.approx(c @ qp.lam - 0.5 * qp.lam @ S @ qp.lam, rel=1e-8)
    slack = B.T @ x + c
    assert np.all(slack <= 1e-9)
    np.testing.assert_allclose(qp.lam * slack, 0.0, atol=1e-9)


@pytest.mark.parametrize('K', [1, 2, 3])
@pytest.mark.parametrize('seed', range(3))
def test_gradient_integration_step_matches_scipy_and_lemma_a3(K, seed):
    eps, zeta = 0.01, 0.02
    rng, H, B = random_problem(6, K, 200 + 10 * K + seed)
    reach = np.sqrt(2 * eps * np.diag(B.T @ np.linalg.solve(H, B)))
    d = rng.normal(size=K)
    F = d + rng.uniform(-0.5, 2.0, size=K) * reach
    F[0] = d[0] + 1.5 * reach[0]               # some constraint is violated
    step = gradient_integration(torch.tensor(B), F, d, lambda V: torch.tensor(H) @ V, eps,
                                zeta, cg_iters=6)
    assert step.kind == 'recovery'
    c = np.minimum(reach, F - d + zeta)        # c_k of eq. (1)
    np.testing.assert_allclose(step.c, c, rtol=1e-10)
    x_t = scipy_min_norm(H, B, c)
    norm_bt = math.sqrt(x_t @ H @ x_t)         # ‖b_t‖ = ‖Bᵀ_chol g_t‖ = √(g_tᵀHg_t)
    # Lemma A.3: ‖b_t‖ ≤ K √(2ε). Its proof uses λ_k ≤ c_k/S_kk, which needs S_jk ≥ 0
    # (no obtuse constraint pair); with obtuse pairs the bound can fail (seen for K = 3).
    S = B.T @ np.linalg.solve(H, B)
    if np.all(S >= 0):
        assert norm_bt <= K * math.sqrt(2 * eps) * (1 + 1e-9)
    x_ref = min(1.0, math.sqrt(2 * eps) / norm_bt) * x_t
    np.testing.assert_allclose(step.direction.numpy(), x_ref, rtol=1e-6, atol=1e-8)
    # Lemma A.3's fixed point: λ_k = max((c_k − Σ_{j≠k} λ_j S_jk)/S_kk, 0)
    lam = step.lam
    fixed = np.maximum((c - (S @ lam - np.diag(S) * lam)) / np.diag(S), 0.0)
    np.testing.assert_allclose(lam, fixed, rtol=1e-7, atol=1e-10)


def test_contradictory_constraints_fall_back_without_nan():
    """b_2 = −b_1 with both violated: the QP is unbounded; the fallback still gives a step."""
    H = np.eye(3)
    b = np.array([1.0, 2.0, 0.5])
    B = np.stack([b, -b], axis=1)
    F, d = np.array([1.0, 2.0]), np.zeros(2)
    with pytest.warns(RuntimeWarning, match='fallback'):
        step = gradient_integration(torch.tensor(B), F, d, lambda V: torch.tensor(H) @ V,
                                    0.01, 0.0, cg_iters=3)
    assert torch.isfinite(step.direction).all()
    assert step.kind == 'recovery'
    x = step.direction.numpy()
    assert 0.5 * x @ x <= 0.01 * (1 + 1e-9)


class _FailingOSQP:
    def setup(self, P, q, A, l, u, **settings):
        self.n = q.shape[0]

    def solve(self, raise_error=None):
        return SimpleNamespace(x=None, info=SimpleNamespace(status='unsolved', status_val=11))


def test_gradient_integration_osqp_failure_falls_back(monkeypatch):
    rng, H, B = random_problem(5, 2, 3)
    F, d = np.array([5.0, 4.0]), np.zeros(2)
    monkeypatch.setattr(tr.osqp, 'OSQP', _FailingOSQP)
    with pytest.warns(RuntimeWarning, match='OSQP'):
        step = gradient_integration(torch.tensor(B), F, d, lambda V: torch.tensor(H) @ V,
                                    0.01, 0.0, cg_iters=5)
    x = step.direction.numpy()
    assert step.kind == 'recovery' and np.all(np.isfinite(x))
    assert 0.5 * x @ H @ x <= 0.01 * (1 + 1e-9)
    k = step.info['k']
    assert B[:, k] @ x < 0                     # the most violated constraint decreases


# ---------------------------------------------------------------------------------------------
# supplement A.2 toy: gradient integration vs the naive one-constraint-at-a-time method
# ---------------------------------------------------------------------------------------------

SQRT3 = math.sqrt(3.0)
TOY_B = np.array([[-1.0, 0.0], [1.0, -2.0]]).T          # columns ∇F_1, ∇F_2
TOY_EPS = 0.125                                          # √(2ε) = 0.5: trust region 0.5
TOY_ZETA = 0.01


def toy_objective_grad(x):
    """∇ of f(x) = √((√3x₁ + x₂ + 2)² + 4(x₁ − √3x₂ + 4)²) (to minimise)."""
    a = SQRT3 * x[0] + x[1] + 2.0
    b = x[0] - SQRT3 * x[1] + 4.0
    f = math.sqrt(a * a + 4.0 * b * b)
    return np.array([SQRT3 * a + 4.0 * b, a - 4.0 * SQRT3 * b]) / f


def toy_constraints(x):
    """F_1 = −x₁ ≤ 0 (x₁ ≥ 0), F_2 = x₁ − 2x₂ ≤ 0; limits d = 0."""
    return np.array([-x[0], x[0] - 2.0 * x[1]])


def run_toy(method: str, max_steps: int = 100):
    hvp = lambda V: V                                    # H = I
    x = np.array([-2.5, -3.0])
    steps, lengths = 0, []
    while np.any(toy_constraints(x) > 0) and steps < max_steps:
        F = toy_constraints(x)
        if method == 'sdac':                             # the full policy step
            st = policy_direction(torch.tensor(-toy_objective_grad(x)), torch.tensor(TOY_B),
                                  F, np.zeros(2), hvp, TOY_EPS, TOY_ZETA, cg_iters=2)
        elif method == 'gi':                             # gradient integration alone
            st = gradient_integration(torch.tensor(TOY_B), F, np.zeros(2), hvp, TOY_EPS,
                                      TOY_ZETA, cg_iters=2)
        else:                                            # naive: first violated constraint
            k = int(np.flatnonzero(F > 0)[0])
            st = gradient_integration(torch.tensor(TOY_B[:, [k]]), F[[k]], np.zeros(1), hvp,
                                      TOY_EPS, TOY_ZETA, cg_iters=2)
        dx = st.direction.numpy()
        lengths.append(float(np.linalg.norm(dx)))
        x = x + dx
        steps += 1
    return steps, lengths, x


def test_toy_gradient_integration_beats_naive():
    gi_steps, gi_len, gi_x = run_toy('gi')
    sd_steps, sd_len, sd_x = run_toy('sdac')
    nv_steps, nv_len, nv_x = run_toy('naive')
    for lengths in (gi_len, sd_len, nv_len):
        assert max(lengths) <= 0.5 + 1e-9                # every step inside the trust region
    for x in (gi_x, sd_x, nv_x):
        assert np.all(toy_constraints(x) <= 0)           # all reached the feasible set
    # The start is 3.905 from the feasible cone's apex, so ≥ 8 steps of 0.5 are needed:
    # gradient integration moves straight there; the naive method zig-zags between the two.
    assert gi_steps == 8 and sd_steps == 8
    assert nv_steps == 22
    assert nv_steps > gi_steps
    assert min(gi_len[:-1]) == pytest.approx(0.5, rel=1e-9)   # full-size steps until close
