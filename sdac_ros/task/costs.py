"""Costs of the locomotion task (supplement eq. 20), a separate (N, 3) vector.

C1 = 1[angle(base z, world z) ≥ a]                 tilt, a = 15° (spec.tilt_threshold)
C2 = 1[CoM height ≤ b]                             com_height, b = spec.com_height_threshold
C3 = Σ_i (1 − ξ_i·ξ̂_i)/(2·n_legs)                  contact_timing, ξ planned (eq. 19),
                                                    ξ̂ measured (−1 = foot on the ground)
Each C3 mismatch adds 1/n_legs, so C3 is the fraction of legs off the planned timing.
With `TaskConfig.tilt_cost_ramp_deg` = w > 0 (a training surrogate, off by default) C1 is
graded: C1' = clip((θ − (a − w))/w, 0, 1) ≥ C1.
"""
from __future__ import annotations

import math

import numpy as np

from sdac_ros.task.config import COST_NAMES, TaskConfig
from sdac_ros.task.gait import central_phases
from sdac_ros.task.observation import gravity_and_norm
from sim_bridge.state import RobotState

__all__ = ['costs', 'tilt_cos', 'COST_NAMES']


def tilt_cos(base_quat: np.ndarray, gravity_norm: np.ndarray | None = None) -> np.ndarray:
    """cos of the angle between the base z-axis and the world z-axis, (N,).

    base_quat (N, 4) world ← base (w, x, y, z), need not be unit: R_zz = (w²−x²−y²+z²)/|q|²;
    gravity_norm = gravity_and_norm(base_quat) when already computed.
    """
    gn = gravity_and_norm(base_quat) if gravity_norm is None else gravity_norm
    # R_zz = −(|q|²·g_z)/|q|²
    return -gn[:, 2] / gn[:, 3]


def _cost_tilt(cos_tilt: np.ndarray, cos_threshold: float) -> np.ndarray:
    """C1 = 1[angle ≥ a] ⇔ 1[cos(angle) ≤ cos a] (cos decreases on [0, π]). (N,) bool."""
    # compare cosines, no arccos on the hot path
    return cos_tilt <= cos_threshold


def _cost_tilt_graded(cos_tilt: np.ndarray, threshold: float, width: float) -> np.ndarray:
    """C1' = clip((θ − (a − w))/w, 0, 1), θ = arccos(cos_tilt); a, w rad. (N,) float."""
    theta = np.arccos(np.clip(cos_tilt, -1.0, 1.0))
    # 0 below a − w, linear up to 1 at a, 1 beyond (C1' ≥ C1 = 1[θ ≥ a])
    return np.clip((theta - (threshold - width)) / width, 0.0, 1.0)


def _cost_com_height(com_height: np.ndarray, threshold: float) -> np.ndarray:
    """C2 = 1[CoM height ≤ b]; com_height (N,) m above the (flat, z = 0) ground. (N,) bool."""
    # indicator of a low centre of mass
    return com_height <= threshold


def _cost_contact_timing(sin_phases: np.ndarray, foot_contact: np.ndarray) -> np.ndarray:
    """C3 = Σ_i (1 − ξ_i·ξ̂_i)/(2·n_legs). sin_phases (N, n_legs) sin φ_i; foot_contact bool.

    ξ_i = +1 (air) ⇔ sin φ_i ≤ 0, ξ̂_i = −1 ⇔ contact; 1 − ξ·ξ̂ is 0 on a match and 2 on a
    mismatch (planned air but touching, or planned ground but lifted), so C3 = mismatches/n_legs.
    """
    n_legs = sin_phases.shape[1]
    # mismatch ⇔ (ξ = +1) == (ξ̂ = −1); mean over the legs
    return np.equal(sin_phases <= 0.0, foot_contact) @ np.full(n_legs, 1.0 / n_legs)


def costs(state: RobotState, t: np.ndarray, com_height: np.ndarray, phase_offsets: np.ndarray,
          tilt_threshold: float, com_height_threshold: float, config: TaskConfig,
          out: np.ndarray | None = None, *, sin_phases: np.ndarray | None = None,
          gravity_norm: np.ndarray | None = None) -> np.ndarray:
    """The cost vector (C1, C2, C3) of eq. 20 for the state s' after a step.

    state: RobotState (N robots); t: (N,) s since the episode start (gait clock of s');
    com_height: (N,) CoM z, m (Pinocchio, `CenterOfMass`); phase_offsets: (n_legs,) φ_i0 rad;
    tilt_threshold: a, rad; com_height_threshold: b, m. Returns (N, 3) float64 in the order
    COST_NAMES; written into `out` when given. sin_phases (N, n_legs) = sin φ(t) and
    gravity_norm = gravity_and_norm(state.base_quat) may be passed when already computed.
    """
    if out is None:
        out = np.empty((state.num, len(COST_NAMES)))
    if sin_phases is None:
        # sin φ_i of the gait clock at the time of s'
        sin_phases = np.sin(central_phases(t, phase_offsets, config.gait_frequency))
    cos_tilt = tilt_cos(state.base_quat, gravity_norm)
    if config.tilt_cost_ramp_deg > 0.0:
        width = math.radians(config.tilt_cost_ramp_deg)
        if width > tilt_threshold:       # the ramp would charge the upright robot
            raise ValueError(f'tilt_cost_ramp_deg {config.tilt_cost_ramp_deg} is wider than the '
                             f'tilt threshold {math.degrees(tilt_threshold):g} deg')
        out[:, 0] = _cost_tilt_graded(cos_tilt, tilt_threshold, width)
    else:
        out[:, 0] = _cost_tilt(cos_tilt, math.cos(tilt_threshold))
    out[:, 1] = _cost_com_height(com_height, com_height_threshold)
    out[:, 2] = _cost_contact_timing(sin_phases, state.foot_contact)
    return out
