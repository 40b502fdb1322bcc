"""Observation layout of the locomotion task (public code: quadrupeds 119, Cassie 99).

Parts, in order (n = joints, n_legs = legs):
  command_lin_vel   3      (v_x^cmd, v_y^cmd, 0), m/s
  command_ang_vel   3      (0, 0, ω_z^cmd), rad/s
  gravity           3      unit gravity direction seen from the base, R_wbᵀ·(0, 0, −1); yaw
                           drops out (R_wb = R_yaw·R_rp ⇒ R_wbᵀ·g = R_rpᵀ·g), i.e. gravity in
                           the yaw-aligned frame expressed in the base frame: roll and pitch
  base_lin_vel      3      base linear velocity, base frame, m/s
  base_ang_vel      3      base angular velocity, base frame, rad/s
  joint_pos         n      q, rad
  joint_vel         n      q̇, rad/s
  phase             2·n_legs  (cos φ_i, sin φ_i) per leg, leg after leg
  hist_joint_err    2·n    (q* − q) at the last two control steps, newest first, rad
  hist_joint_vel    2·n    q̇ at the last two control steps, newest first, rad/s
  hist_joint_target 2·n    q* at the last two control steps, newest first, rad
Total 15 + 2n + 2·n_legs + 6n: 15 + 24 + 8 + 72 = 119 (n = 12, 4 legs), 15 + 20 + 4 + 60 = 99
(n = 10, 2 legs).
"""
from __future__ import annotations

import numpy as np

__all__ = ['observation_layout', 'observation_dim', 'projected_gravity', 'gravity_and_norm',
           'HISTORY_STEPS']

#: control steps of history in the observation
HISTORY_STEPS = 2


def observation_layout(n_joints: int, n_legs: int) -> dict[str, slice]:
    """Slices of each observation part (see the module docstring), in order."""
    n = n_joints
    sizes = (('command_lin_vel', 3), ('command_ang_vel', 3), ('gravity', 3),
             ('base_lin_vel', 3), ('base_ang_vel', 3), ('joint_pos', n), ('joint_vel', n),
             ('phase', 2 * n_legs), ('hist_joint_err', HISTORY_STEPS * n),
             ('hist_joint_vel', HISTORY_STEPS * n), ('hist_joint_target', HISTORY_STEPS * n))
    layout, start = {}, 0
    for name, size in sizes:
        layout[name] = slice(start, start + size)
        start += size
    return layout


def observation_dim(n_joints: int, n_legs: int) -> int:
    """15 + 2n + 2·n_legs + 6n."""
    return 15 + 2 * n_joints + 2 * n_legs + 3 * HISTORY_STEPS * n_joints


def _quadratic_forms() -> np.ndarray:
    """(16, 4) matrix G with (q ⊗ q).reshape(16) @ G = |q|²·(−R[2, 0], −R[2, 1], −R[2, 2]) and
    |q|² in the last column, for q = (w, x, y, z): every entry of R·|q|² is a quadratic form."""
    G = np.zeros((4, 4, 4))
    w, x, y, z = range(4)

    def sym(a: int, b: int, col: int, coef: float) -> None:   # coef·q_a·q_b, split over (a, b)
        G[a, b, col] += coef / 2.0
        G[b, a, col] += coef / 2.0

    sym(w, y, 0, 2.0), sym(x, z, 0, -2.0)                               # 2(wy − xz)
    sym(y, z, 1, -2.0), sym(w, x, 1, -2.0)                              # −2(yz + wx)
    sym(x, x, 2, 1.0), sym(y, y, 2, 1.0), sym(w, w, 2, -1.0), sym(z, z, 2, -1.0)  # x²+y²−w²−z²
    for a in range(4):
        sym(a, a, 3, 1.0)                                               # |q|²
    return G.reshape(16, 4)


_GRAVITY_FORMS = _quadratic_forms()


def gravity_and_norm(base_quat: np.ndarray) -> np.ndarray:
    """(N, 4): |q|²·R_wbᵀ·(0, 0, −1) in columns 0-2 and |q|² in column 3 (one matmul).

    base_quat (N, 4) world ← base (w, x, y, z), need not be unit. Divide columns 0-2 by column
    3 for the unit gravity direction; −column 2 / column 3 is cos(angle(base z, world z)).
    """
    q = base_quat
    # q ⊗ q (N, 16) times the quadratic forms
    return (q[:, :, None] * q[:, None, :]).reshape(q.shape[0], 16) @ _GRAVITY_FORMS


def projected_gravity(base_quat: np.ndarray) -> np.ndarray:
    """R_wbᵀ·(0, 0, −1) = −(third row of R_wb), (N, 3); base_quat (N, 4) (w, x, y, z)."""
    gn = gravity_and_norm(base_quat)
    # normalise by |q|² (1 for a unit quaternion)
    return gn[:, :3] / gn[:, 3:]
