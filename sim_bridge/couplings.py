"""Passive joints that follow actuated ones: the MJCF's joint equalities as data.

A closed linkage (Cassie's push rod holding the tarsus, cassie_coupled.xml) can be modelled
in MuJoCo as a joint equality `joint1 = poly(joint2)` between a passive joint and an
actuated one. The simulator enforces it during dynamics; code that writes a pose directly
(a reset, the reference-gait IK, the CoM of a ROS state that lists only the actuated joints)
must set the passive joint itself. `JointCouplings` reads every active joint equality of the
model whose follower (joint1) is passive and whose leader (joint2) is actuated, with a
linear polynomial (MuJoCo's convention, x0 and y0 the joints' qpos0 values):

    y − y0 = a0 + a1·(x − x0)

and applies it to qpos arrays and to position Jacobians (the actuated joint's column gains
a1 times the passive joint's column, the chain rule). A model without such equalities gives
an empty coupling set, so callers need no special case. Anything else it refuses with a
ValueError (a nonlinear polynomial, an actuated follower, a passive leader): silently
ignoring a constraint would make the written poses wrong.
"""
from __future__ import annotations

import numpy as np

__all__ = ['JointCouplings']


class JointCouplings:
    """The linear joint equalities `passive = a0 + a1·actuated` of a MuJoCo model.

    model: the compiled MjModel; joint_names: the actuated joints in action order.
    Attributes (one entry per coupling, shape (k,)): qadr / dof (the passive joint's qpos and
    qvel addresses), leader (index into joint_names), a0, a1, x0, y0 (qpos0 values).
    """

    def __init__(self, model, joint_names) -> None:
        import mujoco

        actuated = {model.joint(name).id: i for i, name in enumerate(joint_names)}
        rows = []
        for e in range(model.neq):
            if int(model.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT) or not model.eq_active0[e]:
                continue
            j1, j2 = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
            name = model.equality(e).name or f'equality {e}'
            poly = np.asarray(model.eq_data[e, :5], dtype=np.float64)
            if j1 in actuated:
                raise ValueError(f'{name}: joint {model.joint(j1).name!r} is actuated; only a '
                                 'passive joint may follow another')
            if j2 < 0 or j2 not in actuated:
                raise ValueError(f'{name}: joint {model.joint(j1).name!r} must follow an '
                                 'actuated joint (joint2)')
            if np.any(poly[2:] != 0.0):
                raise ValueError(f'{name}: only linear couplings (polycoef a0 a1 0 0 0) are '
                                 f'supported, got {poly.tolist()}')
            rows.append((int(model.jnt_qposadr[j1]), int(model.jnt_dofadr[j1]), actuated[j2],
                         poly[0], poly[1], float(model.qpos0[model.jnt_qposadr[j2]]),
                         float(model.qpos0[model.jnt_qposadr[j1]])))
        cols = list(zip(*rows)) if rows else [()] * 7
        self.qadr = np.array(cols[0], dtype=np.intp)
        self.dof = np.array(cols[1], dtype=np.intp)
        self.leader = np.array(cols[2], dtype=np.intp)
        self.a0, self.a1, self.x0, self.y0 = (np.array(c, dtype=np.float64) for c in cols[3:])

    def __len__(self) -> int:
        return int(self.qadr.size)

    def follower_positions(self, joint_pos: np.ndarray) -> np.ndarray:
        """Passive joint positions (..., k) for actuated joint positions (..., n)."""
        x = np.asarray(joint_pos, dtype=np.float64)[..., self.leader]
        return self.y0 + self.a0 + self.a1 * (x - self.x0)

    def apply(self, qpos: np.ndarray, joint_pos: np.ndarray) -> np.ndarray:
        """Write the passive joints of qpos (..., nq) in place from joint_pos (..., n); returns
        qpos."""
        if len(self):
            qpos[..., self.qadr] = self.follower_positions(joint_pos)
        return qpos

    def jacobian(self, jac: np.ndarray, dofs: np.ndarray) -> np.ndarray:
        """(r, n) Jacobian w.r.t. the actuated joints from a full (r, nv) one: column i is
        ∂/∂q_i = jac[:, dofs[i]] + Σ_couplings led by i of a1·jac[:, passive dof]."""
        J = jac[:, dofs].copy()
        for dof, i, a1 in zip(self.dof, self.leader, self.a1):
            J[:, i] += a1 * jac[:, dof]
        return J
