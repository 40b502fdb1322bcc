"""Trust-region policy step of SDAC (supplement A.6) with gradient integration (A.1, eq. 1).

The policy step linearises the objective J and the K constraint surrogates F_k around the current
actor parameters ψ_t and approximates the KL trust region quadratically (supplement eq. 11):

    x* = argmax_x gᵀx   s.t.  ½ xᵀHx ≤ ε,   b_kᵀx + c_k ≤ 0  (k = 1..K)

with g = ∇J, b_k = ∇F_k (the columns of B, shape (P, K)), H = ∇²KL(π_old‖π) (the Fisher matrix,
(P, P), never formed: only products H·v) and c_k = min(√(2ε b_kᵀH⁻¹b_k), F_k − d_k). Everything
after the K + 1 conjugate-gradient solves H⁻¹[g, B] happens in K-dimensional space through

    q = gᵀH⁻¹g (scalar),   r = BᵀH⁻¹g (K,),   S = BᵀH⁻¹B (K, K).

If the linearised problem is infeasible, gradient integration (supplement eq. 1) takes a step
that decreases all violated constraints at once: g_t = argmin ½gᵀHg s.t. b_kᵀg + c_k ≤ 0 with
c_k = min(√(2ε b_kᵀH⁻¹b_k), F_k − d_k + ζ), scaled into the trust region.

Public API (used by the SDAC update):
    conjugate_gradient, fisher_vector_product, policy_direction, gradient_integration,
    line_search, StepDirection, LineSearchResult.

Shapes: P = number of actor parameters (flattened in parameters_to_vector order), K = number of
constraints, N = number of states, A = action dimension, R = number of right-hand sides.
Units: ε and KL in nats; J, F_k, d_k in the surrogates' own units.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence, Tuple, Union

import numpy as np
import osqp
import scipy.sparse as sparse  # OSQP's own input format (osqp depends on scipy)
import torch

__all__ = [
    'conjugate_gradient',
    'fisher_vector_product',
    'FisherVectorProduct',
    'policy_direction',
    'gradient_integration',
    'constraint_offsets',
    'min_norm_multipliers',
    'trust_region_dual',
    'line_search',
    'StepDirection',
    'LineSearchResult',
    'QPResult',
]

ArrayLike = Union[torch.Tensor, np.ndarray, Sequence[float]]

# Relative margin of the feasibility test: the linearised problem counts as feasible when the
# H-norm of the smallest constraint-satisfying step is ½‖x_min‖²_H ≤ (1 − margin)·ε. At the
# margin the feasible set shrinks to (nearly) one point, where the trust-region step and the
# gradient-integration step coincide; the public SDAC code uses the same 1e-3 margin.
_FEASIBILITY_MARGIN = 1e-3


# ---------------------------------------------------------------------------------------------
# Conjugate gradient
# ---------------------------------------------------------------------------------------------

def conjugate_gradient(
    Avp: Callable[[torch.Tensor], torch.Tensor],
    b: torch.Tensor,
    iters: int = 10,
    tol: float = 1e-10,
) -> torch.Tensor:
    """Solve A x = b for a symmetric positive-definite A given only products A·p.

    Args:
        Avp: p ↦ A p. For b of shape (P, R) it receives and returns (P, R) (all R columns at
            once, so an FVP can batch them).
        b: right-hand side(s), (P,) or (P, R).
        iters: maximum number of CG iterations (≥ 1); exact after P iterations in exact
            arithmetic.
        tol: a column stops once its squared residual ‖b − A x‖² ≤ tol (absolute, as in TRPO).

    Returns:
        x with the shape of b. Column j runs plain CG with its own α_j, β_j; a converged column
        (or one with zero right-hand side) keeps its x and no longer changes, without dividing
        by zero. A column whose curvature pᵀAp is not positive (A not SPD there) stops too. A
        column for which Avp returned non-finite values comes back as NaN, so that the caller
        can detect the broken product (policy_direction then takes no step).
    """
    if iters < 1:
        raise ValueError(f'conjugate_gradient: iters must be >= 1, got {iters}')
    if b.dim() not in (1, 2):
        raise ValueError(f'conjugate_gradient: b must be (P,) or (P, R), got {tuple(b.shape)}')
    squeeze = b.dim() == 1
    B = b.unsqueeze(1) if squeeze else b
    x = torch.zeros_like(B)                       # x_0 = 0
    r = B.clone()                                 # r_0 = b − A x_0 = b
    p = r.clone()                                 # first search direction p_0 = r_0
    rs = (r * r).sum(0)                           # ‖r‖² per column, (R,)
    active = rs > tol                             # columns still iterating, (R,)
    for _ in range(iters):
        if not bool(active.any()):
            break
        Ap = Avp(p)                               # A p, (P, R)
        if Ap.shape != p.shape:
            raise ValueError(f'conjugate_gradient: Avp returned {tuple(Ap.shape)}, '
                             f'expected {tuple(p.shape)}')
        pAp = (p * Ap).sum(0)                     # curvature pᵀAp per column
        broken = active & ~torch.isfinite(pAp)    # non-finite A p: mark the column NaN
        if bool(broken.any()):
            x = torch.where(broken, torch.full_like(x, float('nan')), x)
        active = active & (pAp > 0) & ~broken
        one = torch.ones_like(pAp)
        alpha = torch.where(active, rs / torch.where(active, pAp, one), torch.zeros_like(rs))
        x = x + alpha * p                         # x ← x + α p
        r = r - alpha * Ap                        # r ← r − α A p
        rs_new = (r * r).sum(0)
        beta = torch.where(active, rs_new / torch.where(active, rs, one), torch.zeros_like(rs))
        p = r + beta * p                          # p ← r + β p  (A-conjugate to the previous)
        rs = torch.where(active, rs_new, rs)
        active = active & (rs_new > tol)
    return x.squeeze(1) if squeeze else x


# ---------------------------------------------------------------------------------------------
# Fisher-vector products (Gauss–Newton form)
# ---------------------------------------------------------------------------------------------

class FisherVectorProduct:
    """v ↦ (H + damping·I) v with H the Hessian of the mean KL(π_old‖π) over the states used.

    The policy is a diagonal Gaussian per state (pre-tanh; the tanh squashing is a fixed
    bijection and leaves the KL unchanged). For one state and one action dimension,
        KL = log σ/σ₀ + (σ₀² + (μ₀ − μ)²)/(2σ²) − ½,
    whose Hessian in the outputs (μ, log σ) at π = π_old is diag(1/σ₀², 2) (cross terms vanish).
    By the chain rule at the expansion point (first derivatives of the KL vanish there),
        H = (1/N) Σ_n J_nᵀ M_n J_n,   M_n = diag(1/σ²_n (mean rows), 2 (log σ rows)),
    with J_n = ∂(μ_n, log σ_n)/∂ψ, (2A, P). A product is one Jacobian-vector product (forward
    mode through the double-vjp trick) and one vector-Jacobian product, far cheaper than
    differentiating the KL twice. The forward graph is built once and reused by every call.

    Attributes:
        indices: (N_used,) long tensor of the states used (all states when not subsampled).
        num_params: P.
    """

    def __init__(
        self,
        actor: torch.nn.Module,
        obs_n: torch.Tensor,
        damping: float,
        subsample: Optional[Union[float, int]] = None,
        generator: Optional[torch.Generator] = None,
    ) -> None:
        if not math.isfinite(float(damping)) or damping < 0:
            raise ValueError(f'fisher_vector_product: damping must be finite and >= 0, '
                             f'got {damping}')
        if obs_n.dim() != 2 or obs_n.shape[0] < 1:
            raise ValueError(f'fisher_vector_product: obs_n must be (N, obs_dim) with N >= 1, '
                             f'got {tuple(obs_n.shape)}')
        if not hasattr(actor, 'dist_params'):
            raise ValueError('fisher_vector_product: actor has no dist_params(obs) method')
        n_all = obs_n.shape[0]
        self.indices = _subsample_indices(n_all, subsample, generator, obs_n.device)
        obs = obs_n if self.indices.numel() == n_all else obs_n.index_select(0, self.indices)
        self.damping = float(damping)
        self._params = list(actor.parameters())
        if not self._params:
            raise ValueError('fisher_vector_product: actor has no parameters')
        self._sizes = [p.numel() for p in self._params]
        self.num_params = int(sum(self._sizes))
        n = obs.shape[0]
        with torch.enable_grad():
            mean, log_std = actor.dist_params(obs)          # (N, A) each: pre-tanh Gaussian
            log_std = log_std.expand_as(mean)               # state-independent σ broadcast
            if mean.dim() != 2 or mean.shape[0] != n:
                raise ValueError(f'fisher_vector_product: dist_params returned mean of shape '
                                 f'{tuple(mean.shape)}, expected (N, A) with N = {n}')
            out = torch.cat([mean, log_std], dim=1)         # network outputs y, (N, 2A)
            # Output-space metric M/N: 1/σ² on the mean block, 2 on the log σ block.
            inv_var = torch.exp(-2.0 * log_std.detach())
            self._metric = torch.cat([inv_var, torch.full_like(inv_var, 2.0)], dim=1) / n
            # Double-vjp trick: u ↦ Jᵀu is linear in u; its vjp w.r.t. u gives J v.
            self._u = torch.zeros_like(out, requires_grad=True)
            jt_u = torch.autograd.grad(out, self._params, self._u, create_graph=True,
                                       allow_unused=True)
        self._out = out
        self._jt_u = [t if t is not None else torch.zeros_like(p)
                      for t, p in zip(jt_u, self._params)]
        self._used = [t is not None for t in jt_u]

    def _unflatten(self, V: torch.Tensor) -> list:
        """(P, R) → list of (R, *param.shape) pieces in parameters_to_vector order."""
        R = V.shape[1]
        chunks = torch.split(V.t(), self._sizes, dim=1)
        return [c.reshape(R, *p.shape) for c, p in zip(chunks, self._params)]

    def __call__(self, v: torch.Tensor) -> torch.Tensor:
        squeeze = v.dim() == 1
        V = v.unsqueeze(1) if squeeze else v
        if V.dim() != 2 or V.shape[0] != self.num_params:
            raise ValueError(f'fisher_vector_product: v must be (P,) or (P, R) with P = '
                             f'{self.num_params}, got {tuple(v.shape)}')
        dtype = self._params[0].dtype
        Vp = V.to(dtype)
        R = Vp.shape[1]
        pieces = self._unflatten(Vp)
        # Only parameters that reach the outputs contribute to J v.
        jt_used = [t for t, u in zip(self._jt_u, self._used) if u]
        v_used = [pc for pc, u in zip(pieces, self._used) if u]
        with torch.enable_grad():
            # J v for all R columns at once: (R, N, 2A).
            (jv,) = torch.autograd.grad(jt_used, [self._u], v_used, retain_graph=True,
                                        is_grads_batched=True)
            mjv = jv * self._metric                         # (M/N) J v
            # Jᵀ (M/N) J v: (R, *param.shape) per parameter.
            grads = torch.autograd.grad([self._out], self._params, [mjv], retain_graph=True,
                                        is_grads_batched=True, allow_unused=True)
        flat = torch.cat([(gr if gr is not None else torch.zeros_like(pc)).reshape(R, -1)
                          for gr, pc in zip(grads, pieces)], dim=1).t()   # H v, (P, R)
        hv = flat + self.damping * Vp                       # (H + damping·I) v
        hv = hv.to(v.dtype)
        return hv.squeeze(1) if squeeze else hv


def _subsample_indices(n_all: int, subsample: Optional[Union[float, int]],
                       generator: Optional[torch.Generator],
                       device: torch.device) -> torch.Tensor:
    """Indices of the states used for the Fisher (TRPO practice: a 10–20 % subsample).

    subsample: None → all states; a float in (0, 1] → that fraction (rounded, at least 1);
    an int ≥ 1 → that many states (capped at N). Drawn without replacement with `generator`.
    """
    if subsample is None:
        return torch.arange(n_all, device=device)
    if isinstance(subsample, bool):
        raise ValueError('fisher_vector_product: subsample must be a float or an int, not bool')
    if isinstance(subsample, (int, np.integer)):
        if subsample < 1:
            raise ValueError(f'fisher_vector_product: integer subsample must be >= 1, '
                             f'got {subsample}')
        count = min(int(subsample), n_all)
    else:
        frac = float(subsample)
        if not (0.0 < frac <= 1.0):
            raise ValueError(f'fisher_vector_product: subsample fraction must be in (0, 1], '
                             f'got {subsample}')
        count = max(1, int(round(frac * n_all)))
    if count >= n_all:
        return torch.arange(n_all, device=device)
    gen_device = generator.device if generator is not None else torch.device('cpu')
    perm = torch.randperm(n_all, generator=generator, device=gen_device)
    return perm[:count].sort().values.to(device)


def fisher_vector_product(
    actor: torch.nn.Module,
    obs_n: torch.Tensor,
    damping: float,
    subsample: Optional[Union[float, int]] = None,
    generator: Optional[torch.Generator] = None,
) -> FisherVectorProduct:
    """Return hvp: v (P,) or (P, R) ↦ (H + damping·I) v, see FisherVectorProduct.

    Args:
        actor: module with dist_params(obs_n) -> (mean, log_std), each (N, A).
        obs_n: normalised observations, (N, obs_dim).
        damping: Tikhonov damping added to H (public default 0.01), ≥ 0.
        subsample: fraction in (0, 1] or int count of states used for the Fisher only.
        generator: torch.Generator for the subsample draw (reproducible).
    """
    return FisherVectorProduct(actor, obs_n, damping, subsample=subsample, generator=generator)


# ---------------------------------------------------------------------------------------------
# K-dimensional pieces: offsets c, OSQP dual QP, trust-region dual
# ---------------------------------------------------------------------------------------------

def constraint_offsets(S_diag: np.ndarray, F: np.ndarray, d: np.ndarray, eps: float,
                       slack: float = 0.0, reach_fraction: float = 1.0) -> np.ndarray:
    """c_k = min(ρ·√(2ε·b_kᵀH⁻¹b_k), F_k − d_k + slack), (K,).

    √(2ε b_kᵀH⁻¹b_k) = −min over the trust region of b_kᵀx, so the cap keeps each linearised
    constraint b_kᵀx + c_k ≤ 0 at worst tangent to the region. slack = 0 for the trust-region
    problem, ζ for gradient integration (supplement eq. 1). ρ = reach_fraction (paper: 1);
    with ρ < 1 a violated constraint asks for only that share of the largest first-order
    decrease the region allows, which leaves a feasible set of positive size.
    """
    reach = np.sqrt(2.0 * eps * np.clip(S_diag, 0.0, None))
    return np.minimum(reach_fraction * reach, F - d + slack)


@dataclass
class QPResult:
    """Solution of the K-dimensional dual QP min_{λ≥0} ½λᵀSλ − cᵀλ."""

    lam: np.ndarray
    """λ* ≥ 0, (K,); zeros when not solved."""
    solved: bool
    """True when OSQP reported 'solved' and λ* is finite."""
    status: str
    """OSQP status string (or a short reason when OSQP was not called)."""


def min_norm_multipliers(S: np.ndarray, c: np.ndarray) -> QPResult:
    """Solve the dual of  min_x ½xᵀHx  s.t.  Bᵀx + c ≤ 0  with OSQP.

    Lagrangian ½xᵀHx + λᵀ(Bᵀx + c) is minimised at x = −H⁻¹Bλ, leaving the dual
        max_{λ≥0} −½λᵀSλ + cᵀλ   ⇔   min_{λ≥0} ½λᵀSλ − cᵀλ     (K-dim QP).
    Its solution gives the smallest (H-norm) step satisfying the linearised constraints,
    x = −H⁻¹Bλ* with ½xᵀHx = ½λ*ᵀSλ*; this is the feasibility check of the trust-region
    problem (slack 0) and the gradient-integration direction (slack ζ, eq. 1). An unbounded
    dual (contradictory constraints) comes back as not solved.
    """
    K = c.shape[0]
    if K == 0:
        return QPResult(np.zeros(0), True, 'empty')
    if not (np.all(np.isfinite(S)) and np.all(np.isfinite(c))):
        return QPResult(np.zeros(K), False, 'non-finite input')
    # Diagonal scaling λ = D μ, D = diag(1/√S_kk), gives the QP unit diagonal (conditioning).
    diag = np.diag(S).copy()
    scale = np.where(diag > 0, 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0)), 1.0)
    Ss = S * scale[:, None] * scale[None, :]
    cs = c * scale
    P = sparse.csc_matrix(np.triu(Ss))
    A = sparse.csc_matrix(np.eye(K))
    solver = osqp.OSQP()
    try:
        solver.setup(P, -cs, A, np.zeros(K), np.full(K, np.inf), verbose=False,
                     eps_abs=1e-10, eps_rel=1e-10, max_iter=20000, polishing=False)
        res = solver.solve(raise_error=False)
    except Exception as exc:  # OSQP raises on bad data; report it as a failed solve
        return QPResult(np.zeros(K), False, f'osqp error: {exc}')
    status = str(res.info.status)
    solved = status == 'solved' and res.x is not None
    mu = np.asarray(res.x, dtype=float) if res.x is not None else np.zeros(K)
    if not solved or not np.all(np.isfinite(mu)):
        return QPResult(np.zeros(K), False, status)
    mu = np.clip(mu, 0.0, None)                   # project onto μ ≥ 0
    # Exact refinement on OSQP's active set 𝒜 = {μ_k > 0}: solve S_𝒜𝒜 μ_𝒜 = c_𝒜 and keep it if
    # the KKT conditions hold (μ_𝒜 ≥ 0, (Sμ − c)_j ≥ 0 off 𝒜), i.e. OSQP's own "polishing".
    act = np.flatnonzero(mu > 1e-9 * max(1.0, float(np.max(mu))))
    if act.size:
        try:
            mu_a = np.linalg.solve(Ss[np.ix_(act, act)], cs[act])
        except np.linalg.LinAlgError:
            mu_a = None
        if mu_a is not None and np.all(mu_a >= 0):
            mu_ref = np.zeros(K)
            mu_ref[act] = mu_a
            grad = Ss @ mu_ref - cs               # ∇(½μᵀSμ − cᵀμ), ≥ 0 off the active set
            if np.all(grad >= -1e-9 * (1.0 + np.abs(cs))):
                mu = mu_ref
    return QPResult(mu * scale, True, status)     # back to λ = D μ


def trust_region_dual(q: float, r: np.ndarray, S: np.ndarray, c: np.ndarray,
                      eps: float) -> Optional[dict]:
    """Exact solution of the feasible trust-region problem (11) in K-dimensional space.

    For fixed λ the dual (12) is maximised by ν = √((q − 2rᵀλ + λᵀSλ)/(2ε)), which leaves the
    concave K-dim problem  max_{λ≥0} cᵀλ − √(2ε (q − 2rᵀλ + λᵀSλ)).  Its maximiser has some
    support 𝒜 (the active constraints), and on that face the KKT conditions
        x = H⁻¹(g − B_𝒜λ_𝒜)/ν,  B_𝒜ᵀx = −c_𝒜,  xᵀHx = 2ε
    have the closed form (CPO generalised to K constraints)
        y_r = S_𝒜⁻¹r_𝒜,  y_c = S_𝒜⁻¹c_𝒜,
        1/ν = ρ = √((2ε − c_𝒜ᵀy_c)/(q − r_𝒜ᵀy_r)),   λ_𝒜 = (ρ y_r + y_c)/ρ,
        x = ρ (H⁻¹g − H⁻¹B_𝒜 y_r) − H⁻¹B_𝒜 y_c.
    𝒜 = ∅ is the inactive-constraint case x = √(2ε/q) H⁻¹g. Every face candidate lies on the
    trust-region boundary; among those that satisfy all linearised constraints, the one with the
    largest gᵀx is the optimum (the optimum is one of them). K ≤ ~10 (2^K faces, K×K solves).
    Written with x = α H⁻¹g + H⁻¹B β, every quantity needs only q, r, S:
        gᵀx = αq + rᵀβ,   Bᵀx = αr + Sβ,   xᵀHx = α²q + 2αrᵀβ + βᵀSβ.

    Returns None when no face passes (numerically degenerate), else a dict with alpha, beta
    (K,), lam (K,), nu, face (tuple), objective gᵀx, kkt (λ ≥ 0 on the chosen face).
    """
    K = c.shape[0]
    two_eps = 2.0 * eps
    cap = np.sqrt(two_eps * np.clip(np.diag(S), 0.0, None)) + np.abs(c)
    feas_tol = 1e-7 * (cap + 1e-300)              # slack on b_jᵀx + c_j ≤ 0, per constraint
    best: Optional[dict] = None
    for mask in range(1 << K):
        face = tuple(k for k in range(K) if mask >> k & 1)
        idx = np.array(face, dtype=int)
        if face:
            S_f = S[np.ix_(idx, idx)]
            evals = np.linalg.eigvalsh(S_f)
            if evals[0] <= 1e-12 * max(evals[-1], 1e-300):
                continue                           # dependent constraint gradients: skip face
            y_r = np.linalg.solve(S_f, r[idx])     # S_𝒜⁻¹ r_𝒜
            y_c = np.linalg.solve(S_f, c[idx])     # S_𝒜⁻¹ c_𝒜
            delta = two_eps - float(c[idx] @ y_c)  # room left in the region on the face
            eta = q - float(r[idx] @ y_r)          # part of g outside span(B_𝒜) (H⁻¹-norm²)
        else:
            y_r = y_c = np.zeros(0)
            delta, eta = two_eps, q
        if delta < -1e-9 * two_eps:
            continue                               # the face misses the trust region
        delta = max(delta, 0.0)
        # ρ = 1/ν. η ≈ 0 means g = B_𝒜y_r: gᵀx is constant on the face, so take its min-norm
        # point (ρ = 0), with multipliers λ_𝒜 = y_r, ν = 0 (the region is not binding).
        flat = not eta > 1e-12 * max(q, 1e-300)
        rho = 0.0 if flat else math.sqrt(delta / eta)
        beta = np.zeros(K)
        beta[idx] = -(rho * y_r + y_c)             # x = ρ H⁻¹g + H⁻¹B β
        alpha = rho
        viol = alpha * r + S @ beta + c            # b_jᵀx + c_j for every constraint j
        if np.any(viol > feas_tol):
            continue
        objective = alpha * q + float(r @ beta)    # gᵀx
        if best is None or objective > best['objective']:
            lam = np.zeros(K)
            if flat:
                nu, lam[idx], kkt = 0.0, y_r, bool(np.all(y_r >= -1e-9))
            else:
                lam_over_nu = rho * y_r + y_c      # λ_𝒜/ν, finite even at tangency (ρ = 0)
                kkt = bool(np.all(lam_over_nu >= -1e-9))
                nu = 1.0 / rho if rho > 0 else math.inf
                if face:
                    lam[idx] = lam_over_nu / rho if rho > 0 else np.where(
                        lam_over_nu > 0, math.inf, 0.0)
            best = dict(alpha=alpha, beta=beta, lam=lam, nu=nu, face=face,
                        objective=objective, kkt=kkt)
    return best


# ---------------------------------------------------------------------------------------------
# Policy direction
# ---------------------------------------------------------------------------------------------

@dataclass
class StepDirection:
    """Result of policy_direction / gradient_integration."""

    direction: torch.Tensor
    """Step x in parameter space, (P,), same dtype/device as g; never NaN (zero for 'none')."""
    kind: str
    """'trust_region' (feasible problem), 'recovery' (gradient integration) or 'none'."""
    c: np.ndarray
    """Offsets c_k used by the chosen problem, (K,) (with slack ζ for 'recovery')."""
    lam: np.ndarray
    """Multipliers λ* ≥ 0, (K,) (inf on a constraint touching the region in one point)."""
    nu: float
    """ν* of the trust-region dual (1/ν scales the step); 0 for 'recovery' and 'none'."""
    info: dict = field(default_factory=dict)
    """Diagnostics: q, r, S, feasible, solver_status, predicted_kl (½xᵀHx from q, r, S),
    predicted_dJ (gᵀx), predicted_dF (Bᵀx), scale, fallback, ..."""


def _as_vector(x: ArrayLike, name: str) -> np.ndarray:
    """Any array-like → float64 numpy vector."""
    if isinstance(x, torch.Tensor):
        x = x.detach().to('cpu', torch.float64).numpy()
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f'{name} must be a vector, got shape {arr.shape}')
    return arr


def _check_scalars(eps: float, zeta: float, cg_iters: int) -> None:
    if not math.isfinite(float(eps)) or eps <= 0:
        raise ValueError(f'trust region eps must be finite and > 0, got {eps}')
    if not math.isfinite(float(zeta)) or zeta < 0:
        raise ValueError(f'slack zeta must be finite and >= 0, got {zeta}')
    if int(cg_iters) < 1:
        raise ValueError(f'cg_iters must be >= 1, got {cg_iters}')


def _check_shapes(g: torch.Tensor, B: torch.Tensor, F: np.ndarray, d: np.ndarray) -> int:
    if g.dim() != 1:
        raise ValueError(f'g must be (P,), got {tuple(g.shape)}')
    if B.dim() != 2 or B.shape[0] != g.shape[0]:
        raise ValueError(f'B must be (P, K) with P = {g.shape[0]}, got {tuple(B.shape)}')
    K = B.shape[1]
    if F.shape != (K,) or d.shape != (K,):
        raise ValueError(f'F and d must be (K,) with K = {K}, got {F.shape} and {d.shape}')
    if not np.all(np.isfinite(d)):
        raise ValueError(f'constraint limits d must be finite, got {d}')
    return K


def _psd(S: np.ndarray) -> Tuple[np.ndarray, float]:
    """Symmetrise S (CG is inexact) and clip its eigenvalues at 0; returns (S, min eigenvalue)."""
    S = 0.5 * (S + S.T)
    if S.size == 0:
        return S, 0.0
    evals, evecs = np.linalg.eigh(S)
    if evals[0] < 0:
        S = (evecs * np.clip(evals, 0.0, None)) @ evecs.T
    return S, float(evals[0])


def _none_step(g: torch.Tensor, K: int, reason: str, info: dict) -> StepDirection:
    """No step (zero direction) with a warning naming the reason."""
    warnings.warn(f'policy step skipped: {reason}', RuntimeWarning, stacklevel=3)
    info = dict(info, fallback=reason)
    return StepDirection(torch.zeros_like(g), 'none', np.zeros(K), np.zeros(K), 0.0, info)


def _combine(v: torch.Tensor, W: torch.Tensor, alpha: float, beta: np.ndarray) -> torch.Tensor:
    """x = α H⁻¹g + H⁻¹B β from the CG solutions v = H⁻¹g (P,), W = H⁻¹B (P, K)."""
    x = alpha * v
    if beta.size:
        x = x + W @ torch.as_tensor(beta, dtype=W.dtype, device=W.device)
    return x


def _recovery_step(g: torch.Tensor, W: torch.Tensor, S: np.ndarray, c_rec: np.ndarray,
                   lam: np.ndarray, eps: float, info: dict) -> Optional[StepDirection]:
    """Gradient-integration step from multipliers λ of min_{λ≥0} ½λᵀSλ − c_recᵀλ.

    g_t = −H⁻¹Bλ (the min-H-norm step meeting every b_kᵀx + c_k ≤ 0),
    ‖b_t‖² = g_tᵀHg_t = λᵀSλ, step β_t g_t with β_t = min(1, √(2ε)/‖b_t‖) (Theorem 3.1).
    Returns None when the step is zero or non-finite.
    """
    norm_bt = math.sqrt(max(float(lam @ S @ lam), 0.0))
    if not math.isfinite(norm_bt) or norm_bt <= 0.0:
        return None
    scale = min(1.0, math.sqrt(2.0 * eps) / norm_bt)
    beta = -scale * lam
    x = _combine(torch.zeros_like(g), W, 0.0, beta)
    if not bool(torch.isfinite(x).all()):
        return None
    info = dict(info, scale=scale, norm_bt=norm_bt, predicted_kl=0.5 * scale ** 2 * norm_bt ** 2,
                predicted_dF=S @ beta)
    return StepDirection(x.to(g.dtype), 'recovery', c_rec, lam, 0.0, info)


def _fallback_recovery(g: torch.Tensor, W: torch.Tensor, S: np.ndarray, F: np.ndarray,
                       d: np.ndarray, eps: float, zeta: float, info: dict,
                       reason: str) -> StepDirection:
    """Safe fallback after a failed QP: recover on the violated constraints alone, else none.

    1) OSQP on the violated constraints V = {k: F_k > d_k} only; 2) if that fails too, the
    closed-form single-constraint step for the most violated k (normalised by √S_kk):
    λ_k = c_k/S_kk, g_t = −λ_k H⁻¹b_k; 3) otherwise no step.
    """
    K = F.shape[0]
    warnings.warn(f'policy step fallback: {reason}', RuntimeWarning, stacklevel=3)
    info = dict(info, fallback=reason)
    c_rec = constraint_offsets(np.diag(S), F, d, eps, zeta)
    violated = np.flatnonzero((F > d) & (np.diag(S) > 0) & (c_rec > 0))
    if violated.size == 0:
        return StepDirection(torch.zeros_like(g), 'none', np.zeros(K), np.zeros(K), 0.0, info)
    if violated.size < K:
        sub = min_norm_multipliers(S[np.ix_(violated, violated)], c_rec[violated])
        if sub.solved:
            lam = np.zeros(K)
            lam[violated] = sub.lam
            step = _recovery_step(g, W, S, c_rec, lam, eps,
                                  dict(info, fallback_kind='violated_subset',
                                       solver_status=sub.status))
            if step is not None:
                return step
    # Closed form for one constraint: min ½λ²S_kk − c_kλ → λ_k = c_k/S_kk.
    k = int(violated[np.argmax((F - d)[violated] / np.sqrt(np.diag(S)[violated]))])
    lam = np.zeros(K)
    lam[k] = c_rec[k] / S[k, k]
    step = _recovery_step(g, W, S, c_rec, lam, eps, dict(info, fallback_kind='single', k=k))
    if step is not None:
        return step
    return StepDirection(torch.zeros_like(g), 'none', np.zeros(K), np.zeros(K), 0.0, info)


def policy_direction(
    g: torch.Tensor,
    B: torch.Tensor,
    F: ArrayLike,
    d: ArrayLike,
    hvp: Callable[[torch.Tensor], torch.Tensor],
    eps: float,
    zeta: float,
    cg_iters: int = 10,
    feasibility_margin: float = _FEASIBILITY_MARGIN,
    reach_fraction: float = 1.0,
) -> StepDirection:
    """SDAC policy-update direction (supplement A.6, with gradient integration A.1).

    Args:
        g: ∇J, gradient of the objective to maximise, (P,).
        B: [∇F_1 … ∇F_K], gradients of the constraint surrogates, (P, K).
        F: constraint surrogate values F_k at the current policy, (K,).
        d: limits d_k, (K,).
        hvp: v ↦ (H + damping I) v for v (P, R) (e.g. fisher_vector_product).
        eps: trust-region size ε (KL, nats), > 0.
        zeta: slack ζ ≥ 0 of gradient integration (paper: min_k d_k).
        cg_iters: CG iterations for the single batched solve H⁻¹[g, B].
        feasibility_margin: feasible when ½‖x_min‖²_H ≤ (1 − margin) ε (see module constant).
        reach_fraction: ρ in (0, 1], the cap of the trust-region offsets
            c_k = min(ρ·√(2ε b_kᵀH⁻¹b_k), F_k − d_k) (paper: 1; see SDACConfig.reach_fraction).
            Gradient integration keeps the paper's cap.

    Returns:
        StepDirection (kind 'trust_region', 'recovery' or 'none'); the line search picks the
        step fraction.

    Raises:
        ValueError: ε ≤ 0 or non-finite, ζ < 0, bad shapes, non-finite d. Non-finite g, B or F
        (data problems) do not raise: they give kind 'none' (zero step) with a RuntimeWarning.
    """
    _check_scalars(eps, zeta, cg_iters)
    if not 0.0 < float(reach_fraction) <= 1.0:
        raise ValueError(f'reach_fraction must be in (0, 1], got {reach_fraction}')
    F = _as_vector(F, 'F')
    d = _as_vector(d, 'd')
    K = _check_shapes(g, B, F, d)
    eps = float(eps)
    info: dict = dict(K=K)
    if not (bool(torch.isfinite(g).all()) and bool(torch.isfinite(B).all())
            and np.all(np.isfinite(F))):
        return _none_step(g, K, 'non-finite g, B or F', info)

    # One batched CG: H⁻¹[g, B], (P, K + 1).
    X = conjugate_gradient(hvp, torch.cat([g.unsqueeze(1), B.to(g.dtype)], dim=1),
                           iters=int(cg_iters))
    if not bool(torch.isfinite(X).all()):
        return _none_step(g, K, 'non-finite conjugate-gradient solution', info)
    v, W = X[:, 0], X[:, 1:]                                  # H⁻¹g (P,), H⁻¹B (P, K)
    g64, B64 = g.detach().double(), B.detach().double()
    q = float(g64 @ v.double())                               # q = gᵀH⁻¹g
    r = (B64.t() @ v.double()).cpu().numpy()                  # r = BᵀH⁻¹g, (K,)
    S_raw = (B64.t() @ W.double()).cpu().numpy()              # S = BᵀH⁻¹B, (K, K)
    S, s_min = _psd(S_raw)
    info.update(q=q, r=r, S=S, S_min_eig=s_min)
    if not (math.isfinite(q) and np.all(np.isfinite(r)) and np.all(np.isfinite(S))):
        return _none_step(g, K, 'non-finite q, r or S', info)
    if q < 0:
        return _none_step(g, K, f'negative gᵀH⁻¹g = {q:.3g} (H not positive definite?)', info)

    # Trust-region offsets c_k = min(ρ·√(2ε b_kᵀH⁻¹b_k), F_k − d_k).
    c = constraint_offsets(np.diag(S), F, d, eps, reach_fraction=reach_fraction)
    info['c_trust_region'] = c

    # Feasibility: the smallest step meeting all linearised constraints, x_min = −H⁻¹Bλ_f
    # (min_{λ≥0} ½λᵀSλ − cᵀλ, OSQP), must lie inside the region: ½λ_fᵀSλ_f ≤ (1 − m) ε.
    # With every c_k ≤ 0 (no constraint violated) x = 0 is feasible and no QP is needed.
    if np.all(c <= 0):
        feasible, min_kl, status = True, 0.0, 'trivial'
    else:
        qp = min_norm_multipliers(S, c)
        status = qp.status
        if not qp.solved:
            info.update(solver_status=status, feasible=None)
            return _fallback_recovery(g, W, S, F, d, eps, zeta, info,
                                      f'OSQP feasibility QP not solved ({status})')
        min_kl = 0.5 * float(qp.lam @ S @ qp.lam)
        feasible = min_kl <= (1.0 - feasibility_margin) * eps
    info.update(feasible=feasible, min_norm_kl=min_kl, solver_status=status)

    if feasible:
        sol = trust_region_dual(q, r, S, c, eps)
        if sol is None:
            return _fallback_recovery(g, W, S, F, d, eps, zeta, info,
                                      'trust-region dual found no feasible face')
        x = _combine(v, W, sol['alpha'], sol['beta'])
        if not bool(torch.isfinite(x).all()):
            return _none_step(g, K, 'non-finite trust-region step', info)
        a, b = sol['alpha'], sol['beta']
        info.update(face=sol['face'], kkt=sol['kkt'], predicted_dJ=sol['objective'],
                    predicted_dF=a * r + S @ b,
                    predicted_kl=0.5 * (a * a * q + 2 * a * float(r @ b) + float(b @ S @ b)))
        return StepDirection(x.to(g.dtype), 'trust_region', c, sol['lam'], float(sol['nu']),
                             info)

    # Infeasible: gradient integration (supplement eq. 1) with the slack ζ.
    return _integrate(g, W, S, F, d, eps, zeta, K, info,
                      'zero or non-finite gradient-integration step', r=r)


def _integrate(g: torch.Tensor, W: torch.Tensor, S: np.ndarray, F: np.ndarray, d: np.ndarray,
               eps: float, zeta: float, K: int, info: dict, empty_reason: str,
               r: Optional[np.ndarray] = None) -> StepDirection:
    """Gradient integration from H⁻¹B = W and S = BᵀH⁻¹B: the dual QP (OSQP), its fallback
    when OSQP fails, and the step scaled to the trust region. With r = BᵀH⁻¹g, the predicted
    change of the objective, ΔJ ≈ rᵀ(−scale·λ), is recorded too."""
    c_rec = constraint_offsets(np.diag(S), F, d, eps, zeta)
    info['c_recovery'] = c_rec
    qp = min_norm_multipliers(S, c_rec)
    info['solver_status'] = qp.status
    if not qp.solved:
        return _fallback_recovery(g, W, S, F, d, eps, zeta, info,
                                  f'OSQP gradient-integration QP not solved ({qp.status})')
    step = _recovery_step(g, W, S, c_rec, qp.lam, eps, info)
    if step is None:
        return _none_step(g, K, empty_reason, info)
    if r is not None:
        step.info['predicted_dJ'] = float(r @ (-step.info['scale'] * qp.lam))
    return step


def gradient_integration(
    B: torch.Tensor,
    F: ArrayLike,
    d: ArrayLike,
    hvp: Callable[[torch.Tensor], torch.Tensor],
    eps: float,
    zeta: float,
    cg_iters: int = 10,
) -> StepDirection:
    """Gradient-integration step alone (supplement eq. 1), whatever the feasibility.

    g_t = argmin ½gᵀHg s.t. b_kᵀg + c_k ≤ 0, c_k = min(√(2ε b_kᵀH⁻¹b_k), F_k − d_k + ζ),
    solved in its dual (OSQP), step min(1, √(2ε)/‖b_t‖)·g_t. kind 'recovery' (or 'none' with
    a warning when nothing needs recovering or the solve fails without a usable fallback).
    """
    _check_scalars(eps, zeta, cg_iters)
    F = _as_vector(F, 'F')
    d = _as_vector(d, 'd')
    if B.dim() != 2:
        raise ValueError(f'B must be (P, K), got {tuple(B.shape)}')
    zero = torch.zeros(B.shape[0], dtype=B.dtype, device=B.device)
    K = _check_shapes(zero, B, F, d)
    info: dict = dict(K=K)
    if not (bool(torch.isfinite(B).all()) and np.all(np.isfinite(F))):
        return _none_step(zero, K, 'non-finite B or F', info)
    W = conjugate_gradient(hvp, B, iters=int(cg_iters))       # H⁻¹B, (P, K)
    if not bool(torch.isfinite(W).all()):
        return _none_step(zero, K, 'non-finite conjugate-gradient solution', info)
    S, s_min = _psd((B.double().t() @ W.double()).cpu().numpy())
    info.update(S=S, S_min_eig=s_min)
    return _integrate(zero, W, S, F, d, eps, zeta, K, info,
                      'nothing to recover (zero gradient-integration step)')


# ---------------------------------------------------------------------------------------------
# Line search
# ---------------------------------------------------------------------------------------------

@dataclass
class LineSearchResult:
    """Outcome of the backtracking line search."""

    params: torch.Tensor
    """Accepted flat parameters, (P,) (params0 itself when nothing was accepted)."""
    accepted: bool
    """True when some step fraction passed every test."""
    step_fraction: float
    """decay^n_backtracks of the accepted step; 0 when none was accepted."""
    n_backtracks: int
    """Rejected tries before the accepted one (max_iters when none was accepted)."""
    kl: float
    """KL(π_old‖π) at the returned params (0 when none accepted)."""
    J: float
    """Objective at the returned params."""
    F: np.ndarray
    """Constraint surrogates at the returned params, (K,)."""
    vetoed: bool = False
    """True when a fraction passed every test but `accept` turned it down (no step)."""


def line_search(
    params0: torch.Tensor,
    direction: torch.Tensor,
    evaluate: Callable[[torch.Tensor], Tuple[float, ArrayLike, float]],
    J0: float,
    F0: ArrayLike,
    c: ArrayLike,
    kind: str,
    eps: float,
    decay: float = 0.8,
    max_iters: int = 10,
    d: Optional[ArrayLike] = None,
    accept: Optional[Callable[[torch.Tensor], bool]] = None,
) -> LineSearchResult:
    """Backtracking line search of the SDAC policy step, with an iteration cap.

    Tries ψ = ψ₀ + β·x for β = 1, decay, decay², … (at most max_iters evaluations) and accepts
    the first β with
        KL(π_old‖π_ψ) ≤ 1.5 ε,
        J(ψ) ≥ J₀ unless some constraint is violated (kind 'recovery', any c_k > 0, or any
            F0 > d when d is given),
        F_k(ψ) − F_k(ψ₀) ≤ max(−c_k, 0) for every k.
    Non-finite evaluations are rejected. After the cap (or for kind 'none') it returns ψ₀ with
    accepted False (no step).

    accept(params_flat) -> bool, optional: a last test of the first β that passes the others
    (e.g. a simulated rollout, TrainConfig.step_check_robots). It is asked once: on False the
    search returns ψ₀ with accepted False and vetoed True, since a smaller fraction of the
    same direction is a nearly identical policy.

    evaluate(params_flat) -> (J, F (K,), kl) at the given flat parameters.
    """
    if not math.isfinite(float(eps)) or eps <= 0:
        raise ValueError(f'line_search: eps must be finite and > 0, got {eps}')
    if not (0.0 < decay < 1.0):
        raise ValueError(f'line_search: decay must be in (0, 1), got {decay}')
    if int(max_iters) < 1:
        raise ValueError(f'line_search: max_iters must be >= 1, got {max_iters}')
    if kind not in ('trust_region', 'recovery', 'none'):
        raise ValueError(f"line_search: kind must be 'trust_region', 'recovery' or 'none', "
                         f'got {kind!r}')
    if params0.shape != direction.shape:
        raise ValueError(f'line_search: params0 {tuple(params0.shape)} and direction '
                         f'{tuple(direction.shape)} differ in shape')
    F0 = _as_vector(F0, 'F0')
    c = _as_vector(c, 'c')
    if c.shape != F0.shape:
        raise ValueError(f'line_search: c {c.shape} and F0 {F0.shape} differ in shape')
    J0 = float(J0)
    no_step = LineSearchResult(params0, False, 0.0, int(max_iters), 0.0, J0, F0)
    if kind == 'none' or not bool(torch.isfinite(direction).all()):
        return LineSearchResult(params0, False, 0.0, 0, 0.0, J0, F0)
    violated = kind == 'recovery' or bool(np.any(c > 0))
    if d is not None:
        violated = violated or bool(np.any(F0 > _as_vector(d, 'd')))
    allowed_rise = np.maximum(-c, 0.0)                # F_k may rise by at most max(−c_k, 0)
    fraction = 1.0
    for i in range(int(max_iters)):
        params = params0 + fraction * direction        # ψ = ψ₀ + β x
        J, F, kl = evaluate(params)
        J, kl = float(J), float(kl)
        F = _as_vector(F, 'F')
        ok = (math.isfinite(J) and math.isfinite(kl) and np.all(np.isfinite(F))
              and kl <= 1.5 * eps                      # trust region (with 50 % slack)
              and (violated or J >= J0)                # objective must not drop
              and np.all(F - F0 <= allowed_rise))      # constraints within their budget
        if ok:
            if accept is not None and not accept(params):
                return LineSearchResult(params0, False, 0.0, i, 0.0, J0, F0, vetoed=True)
            return LineSearchResult(params, True, fraction, i, kl, J, F)
        fraction *= decay
    return no_step
