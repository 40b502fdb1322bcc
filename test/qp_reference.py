"""A reference solver for the min-norm QP of eq. (1), independent of the code under test:
SciPy's SLSQP on the primal, with its answer certified by the KKT conditions.

SLSQP at a tight ftol may stop with status 8 ("Positive directional derivative for
linesearch") at a point that is already optimal to machine precision (SciPy 1.17.1 does so on
some of these problems). A convex QP's optimum is certified by KKT, so the answer is accepted
when the certificate holds, whatever SLSQP's status says, and refused when it does not.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize


def kkt_residual(H, B, c, x, active_tol: float = 1e-9) -> float:
    """Largest violation of the KKT conditions of min ½xᵀHx s.t. Bᵀx + c ≤ 0 at x.

    Feasibility max(Bᵀx + c, 0); with A the active constraints (|b_kᵀx + c_k| ≤ active_tol),
    stationarity Hx + B_A λ_A = 0 with λ_A the least-squares multipliers, and their sign
    max(−λ_A, 0). Inactive constraints have λ_k = 0 (complementarity).
    """
    s = B.T @ x + c
    grad = H @ x
    active = np.abs(s) <= active_tol * max(1.0, float(np.abs(c).max()))
    viol = max(float(s.max()), 0.0)
    if not active.any():
        return max(viol, float(np.abs(grad).max()))
    lam, *_ = np.linalg.lstsq(B[:, active], -grad, rcond=None)
    stationarity = float(np.abs(grad + B[:, active] @ lam).max())
    return max(viol, stationarity, float(max(-lam.min(), 0.0)))


def scipy_min_norm(H, B, c, tol: float = 1e-7) -> np.ndarray:
    """x* = argmin ½xᵀHx s.t. b_kᵀx + c_k ≤ 0 (k = 1..K), by SLSQP, KKT-certified to tol."""
    cons = [{'type': 'ineq', 'fun': lambda x, k=k: -(B[:, k] @ x + c[k]),
             'jac': lambda x, k=k: -B[:, k]} for k in range(B.shape[1])]
    res = minimize(lambda x: 0.5 * x @ H @ x, np.zeros(H.shape[0]), jac=lambda x: H @ x,
                   constraints=cons, method='SLSQP', options=dict(ftol=1e-16, maxiter=1000))
    r = kkt_residual(H, B, c, res.x)
    assert r <= tol, f'SLSQP: {res.message}; KKT residual {r:.2e}'
    return res.x
