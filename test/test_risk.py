"""Risk measures: σ_α, mean-std, exact CVaR_α, validation."""
import math

import numpy as np
import pytest
import torch

from sdac_ros.agent.risk import check_alpha, cvar_risk, mean_std_risk, risk_measure, sigma_alpha


def test_sigma_alpha_values():
    assert sigma_alpha(1.0) == 0.0
    assert sigma_alpha(0.5) == pytest.approx(0.7979, abs=1e-4)     # √(2/π)
    assert sigma_alpha(0.25) == pytest.approx(1.2711, abs=1e-4)
    # CVaR of a standard normal's upper tail, by Monte Carlo
    x = np.sort(np.random.default_rng(0).standard_normal(2_000_000))
    assert x[-len(x) // 8:].mean() == pytest.approx(sigma_alpha(0.125), abs=5e-3)


@pytest.mark.parametrize('alpha', [0.0, -0.1, 1.01, math.nan, 'x'])
def test_alpha_validation(alpha):
    with pytest.raises(ValueError, match='α'):
        check_alpha(alpha)
    with pytest.raises(ValueError):
        mean_std_risk(torch.zeros(3), alpha)
    with pytest.raises(ValueError):
        cvar_risk(torch.zeros(3), alpha)


def test_mean_std_over_all_atoms():
    atoms = torch.tensor([[1.0, 2.0, 3.0], [5.0, 7.0, 9.0]])        # e.g. (critics, quantiles)
    mean, std = atoms.mean(), atoms.std(unbiased=False)
    assert float(mean_std_risk(atoms, 1.0)) == pytest.approx(float(mean))
    expected = float(mean + 1.27111 * std)
    assert float(mean_std_risk(atoms, 0.25)) == pytest.approx(expected, rel=1e-5)
    # start_dim keeps leading dims: one risk per signal
    per = mean_std_risk(torch.stack([atoms, 2 * atoms]), 0.5, start_dim=1)
    assert per.shape == (2,)
    assert float(per[1]) == pytest.approx(2 * float(per[0]), rel=1e-6)


def test_cvar_exact_with_fractional_atom():
    atoms = torch.arange(1.0, 11.0)                                 # 10 equal-mass atoms
    # α = 0.25: tail mass 2.5 atoms = 10, 9 and half of 8
    assert float(cvar_risk(atoms, 0.25)) == pytest.approx((10 + 9 + 0.5 * 8) / 2.5)
    assert float(cvar_risk(atoms, 0.2)) == pytest.approx(9.5)       # exactly two atoms
    assert float(cvar_risk(atoms, 1.0)) == pytest.approx(5.5)       # the mean
    assert float(cvar_risk(atoms[torch.randperm(10)], 0.25)) == pytest.approx(9.2)  # any order
    per = cvar_risk(torch.stack([atoms, -atoms]), 0.2, start_dim=1)
    np.testing.assert_allclose(per.numpy(), [9.5, -1.5])


def test_cvar_matches_mean_std_for_gaussian_atoms():
    taus = (torch.arange(2000) + 0.5) / 2000
    atoms = 3.0 + 2.0 * torch.distributions.Normal(0.0, 1.0).icdf(taus)   # N(3, 2²) quantiles
    for alpha in (0.25, 0.5):
        assert float(cvar_risk(atoms, alpha)) == pytest.approx(
            float(mean_std_risk(atoms, alpha)), rel=5e-3)


def test_gradients_finite_when_atoms_coincide():
    atoms = torch.full((2, 4), 3.0, requires_grad=True)
    for name in ('mean_std', 'cvar'):
        (grad,) = torch.autograd.grad(risk_measure(name, atoms, 0.5), atoms)
        assert torch.isfinite(grad).all()
    with pytest.raises(ValueError, match='unknown risk'):
        risk_measure('var', atoms, 0.5)
