"""Risk measures of a cost distribution given by quantile atoms.

* mean-std (public code, a Gaussian stand-in for CVaR_α): F = mean(Z) + σ_α·std(Z),
  σ_α = φ(Φ⁻¹(α))/α, mean and std over batch × critics × quantiles.
* CVaR_α: the mean of the upper α tail of the pooled atoms (costs: high is bad).

Both reduce over every dimension from `start_dim` on; the leading dimensions are kept
(e.g. atoms (K, C, N, M) with start_dim=1 → one risk per cost, shape (K,)).
"""
from __future__ import annotations

import math
from statistics import NormalDist

import torch

__all__ = ['check_alpha', 'sigma_alpha', 'mean_std_risk', 'cvar_risk', 'risk_measure']

_VAR_FLOOR = 1e-12   # keeps d std / d atoms finite when all atoms coincide


def check_alpha(alpha: float) -> float:
    """Validate a risk level α ∈ (0, 1]; returns it as a float."""
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        raise ValueError(f'risk level α must be a number in (0, 1], got {alpha!r}') from None
    if not (0.0 < a <= 1.0) or math.isnan(a):
        raise ValueError(f'risk level α must be in (0, 1], got {alpha}')
    return a


def sigma_alpha(alpha: float) -> float:
    """σ_α = φ(Φ⁻¹(α))/α: CVaR_α of a standard normal (upper tail). α = 1 → 0."""
    a = check_alpha(alpha)
    if a == 1.0:
        return 0.0
    nd = NormalDist()
    # φ(Φ⁻¹(α))/α: density at the α-quantile over the tail mass
    return nd.pdf(nd.inv_cdf(a)) / a


def mean_std_risk(atoms: torch.Tensor, alpha: float, start_dim: int = 0) -> torch.Tensor:
    """mean + σ_α·std over the dimensions from `start_dim` on (population std)."""
    s = sigma_alpha(alpha)
    flat = atoms.flatten(start_dim)                      # (..., n)
    mean = flat.mean(-1)                                 # (...)
    if s == 0.0:
        return mean
    var = (flat - mean.unsqueeze(-1)).square().mean(-1)  # population variance
    return mean + s * torch.sqrt(var.clamp_min(_VAR_FLOOR))


def cvar_risk(atoms: torch.Tensor, alpha: float, start_dim: int = 0) -> torch.Tensor:
    """Exact CVaR_α (upper tail) of the pooled equal-mass atoms.

    With n atoms of mass 1/n and αn = m + f (integer m, fraction f): CVaR_α =
    (sum of the m largest + f × the (m+1)-th largest)/(αn).
    """
    a = check_alpha(alpha)
    flat = atoms.flatten(start_dim)                      # (..., n)
    n = flat.shape[-1]
    if a == 1.0:
        return flat.mean(-1)
    tail = a * n                                         # tail mass in atoms
    m = int(math.floor(tail + 1e-9))
    frac = tail - m
    k = min(n, m + 1)
    top = torch.topk(flat, k, dim=-1, largest=True, sorted=True).values   # (..., k)
    total = top[..., :m].sum(-1)
    if frac > 1e-9 and m < n:
        total = total + frac * top[..., m]               # the fractional atom
    return total / tail


def risk_measure(name: str, atoms: torch.Tensor, alpha: float,
                 start_dim: int = 0) -> torch.Tensor:
    """Dispatch on the config's risk name ('mean_std' | 'cvar')."""
    if name == 'mean_std':
        return mean_std_risk(atoms, alpha, start_dim)
    if name == 'cvar':
        return cvar_risk(atoms, alpha, start_dim)
    raise ValueError(f"unknown risk measure {name!r}; use 'mean_std' or 'cvar'")
