"""The gait clock: central phases and the planned foot contacts (supplement eq. 19)."""
from __future__ import annotations

import numpy as np

__all__ = ['central_phases', 'planned_contact', 'measured_contact', 'swing_profile']


def central_phases(t: np.ndarray, phase_offsets: np.ndarray, frequency: float) -> np.ndarray:
    """φ_i(t) = φ_i0 + f·t.

    t: (N,) time since the episode start, s; phase_offsets: (n_legs,) φ_i0, rad;
    frequency: f, rad/s. Returns (N, n_legs) rad (not wrapped).
    """
    # φ = φ0 + f·t, broadcast (N, 1) × (n_legs,)
    t = np.asarray(t, dtype=np.float64)
    return t[:, None] * frequency + phase_offsets


def planned_contact(phases: np.ndarray) -> np.ndarray:
    """ξ_i = −1 + 2·1[sin φ_i ≤ 0] (eq. 19): −1 = foot planned on the ground, +1 in the air.

    phases: (N, n_legs) rad. Returns (N, n_legs) float64 in {−1, +1}.
    """
    # 1[sin φ ≤ 0] → ξ = 2·1[·] − 1
    return np.where(np.sin(phases) <= 0.0, 1.0, -1.0)


def measured_contact(foot_contact: np.ndarray) -> np.ndarray:
    """ξ̂_i: −1 when the foot touches the ground, +1 otherwise. (N, n_legs) bool → float64."""
    # contact → −1, air → +1
    return np.where(foot_contact, -1.0, 1.0)


def swing_profile(phases: np.ndarray) -> np.ndarray:
    """Reference swing height fraction s_i = max(−sin φ_i, 0) ∈ [0, 1] (trajectory generator).

    Non-zero only in the planned swing (ξ_i = +1 ⇔ sin φ_i ≤ 0), peak 1 at sin φ_i = −1.
    phases: (N, n_legs) rad. Returns (N, n_legs).
    """
    # the swing half of the clock (ξ = +1) is sin φ ≤ 0
    return np.maximum(-np.sin(phases), 0.0)
