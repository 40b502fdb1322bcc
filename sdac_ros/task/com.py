"""Centre of mass from Pinocchio on the robot's own MJCF (cost C2 of eq. 20).

The Pinocchio model is built from the same MJCF file MuJoCo simulates
(`pinocchio.buildModelFromMJCFAndRootJoint` with a free flyer; a free joint already in the
file is used as that root). Configurations are mapped MuJoCo qpos → Pinocchio q by joint
name, with the quaternion reordered: MuJoCo stores (w, x, y, z), Pinocchio (x, y, z, w).
"""
from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pinocchio as pin

from sim_bridge.couplings import JointCouplings
from sim_bridge.state import RobotState

__all__ = ['CenterOfMass']

_FREE_NQ = 7   # Pinocchio free flyer: (x, y, z, qx, qy, qz, qw)
_BALL_NQ = 4   # Pinocchio spherical joint: (qx, qy, qz, qw)


class CenterOfMass:
    """Batched CoM of N robots, world frame, m.

    `com(state)` uses a RobotState (base pose + actuated joints; passive joints coupled to
    them by a joint equality follow them, other joints that are not actuated, e.g. passive
    springs, stay at the model's reference qpos0); `com.from_qpos(qpos)` uses
    full MuJoCo coordinates (exact for every joint). Both return (N, 3).
    """

    def __init__(self, spec) -> None:
        path = str(spec.model_path)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', DeprecationWarning)
            # free-flyer root; the file's own free joint (if any) becomes that root
            self.model = pin.buildModelFromMJCFAndRootJoint(path, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        mj = mujoco.MjModel.from_xml_path(path)
        self.nq_mujoco = int(mj.nq)
        #: perm[k] = MuJoCo qpos index feeding Pinocchio q[k], shape (nq_pin,)
        self.perm = self._qpos_permutation(mj, spec)
        self.mass = float(sum(inertia.mass for inertia in self.model.inertias))
        # RobotState → MuJoCo qpos template: reference pose for joints the state lacks
        self._qpos0 = np.array(mj.qpos0, dtype=np.float64)
        free = [j for j in range(mj.njnt) if mj.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        self._free_adr = int(mj.jnt_qposadr[free[0]])
        self._joint_adr = np.array([mj.jnt_qposadr[mj.joint(name).id]
                                    for name in spec.joint_names], dtype=np.intp)
        self._couplings = JointCouplings(mj, spec.joint_names)

    def _qpos_permutation(self, mj: mujoco.MjModel, spec) -> np.ndarray:
        """Index array (nq_pin,) taking MuJoCo qpos to Pinocchio q, quaternions reordered."""
        free = [j for j in range(mj.njnt) if mj.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            raise ValueError(f'{spec.model_path}: expected one free joint (the floating base), '
                             f'found {len(free)}')
        mj_names = {mj.joint(j).name: j for j in range(mj.njnt)}
        perm = np.full(self.model.nq, -1, dtype=np.intp)
        for jid in range(1, self.model.njoints):
            jm, name = self.model.joints[jid], self.model.names[jid]
            if jm.nq == _FREE_NQ:
                j = free[0]   # the floating base, whatever Pinocchio named it
            elif name in mj_names:
                j = mj_names[name]
            else:
                raise KeyError(f'{spec.model_path}: Pinocchio joint {name!r} has no MuJoCo '
                               'joint of that name')
            a, iq = int(mj.jnt_qposadr[j]), jm.idx_q
            if jm.nq == _FREE_NQ:
                # position, then (x, y, z) ← qpos[a+4:a+7], w ← qpos[a+3]
                perm[iq:iq + 7] = [a, a + 1, a + 2, a + 4, a + 5, a + 6, a + 3]
            elif jm.nq == _BALL_NQ:
                perm[iq:iq + 4] = [a + 1, a + 2, a + 3, a]
            elif jm.nq == 1:
                perm[iq] = a
            else:
                raise ValueError(f'{spec.model_path}: joint {name!r} of Pinocchio type '
                                 f'{jm.shortname()} is not supported')
        if np.any(perm < 0):
            raise ValueError(f'{spec.model_path}: Pinocchio coordinates left unmapped')
        return perm

    def from_qpos(self, qpos: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """CoM for MuJoCo coordinates qpos (N, nq_mujoco) → (N, 3) world frame, m."""
        qpos = np.asarray(qpos, dtype=np.float64)
        if qpos.ndim != 2 or qpos.shape[1] != self.nq_mujoco:
            raise ValueError(f'qpos must have shape (N, {self.nq_mujoco}), got {qpos.shape}')
        # MuJoCo qpos → Pinocchio q for every robot at once
        q = qpos[:, self.perm]
        if out is None:
            out = np.empty((q.shape[0], 3))
        model, data, com = self.model, self.data, pin.centerOfMass
        for i in range(q.shape[0]):   # ~2 µs per robot in Pinocchio
            out[i] = com(model, data, q[i], False)
        return out

    def state_to_qpos(self, state: RobotState) -> np.ndarray:
        """MuJoCo qpos (N, nq) from a RobotState; passive joints coupled to actuated ones
        follow them (sim_bridge.couplings), other joints the state lacks stay at qpos0."""
        qpos = np.repeat(self._qpos0[None, :], state.num, axis=0)
        a = self._free_adr
        qpos[:, a:a + 3] = state.base_pos
        qpos[:, a + 3:a + 7] = state.base_quat
        qpos[:, self._joint_adr] = state.joint_pos
        return self._couplings.apply(qpos, state.joint_pos)

    def __call__(self, state: RobotState, out: np.ndarray | None = None) -> np.ndarray:
        """CoM of the robots in `state`, (N, 3) world frame, m."""
        return self.from_qpos(self.state_to_qpos(state), out)
