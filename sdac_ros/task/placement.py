"""Swing-leg placement term of the reference (TaskConfig.placement_gains; off by default).

A deviation from the paper's task, like the ankle term: the reference gets state feedback
(as in policies modulating trajectory generators) so that a biped stepping with a higher foot
lift stays up under exploration noise. Per robot and control step, from the observed state,
with the stance legs those in planned contact (sin φ_i ≤ 0) and the others swinging:

    d_x = (c − p̄_stance) · h          CoM c ahead of the mean stance foot p̄, along the
                                      heading h = (cos ψ, sin ψ) in the ground plane, m
    v_y = v · l                        base velocity (world frame) along l = (−sin ψ, cos ψ)
    Δq[pitch joint of swing leg i] = s^x_i · c_d · d_x
    Δq[roll joint of swing leg i]  = s^y_i · (k_vy · v_y + k_φ · φ)

φ the base roll (R = R_z(ψ)·R_y(θ)·R_x(φ)). s^x_i = sign ∂x_foot/∂q (the pitch joint moves
the foot forwards for s^x_i·δ > 0) and s^y_i = sign ∂y_foot/∂q (the roll joint moves it to
the left) are read off the robot's model at its standing pose, so the gains mean the same
for every robot and leg: c_d > 0 moves the swing foot forwards when the CoM is ahead of the
stance foot, k_vy > 0 moves it to the side the base drifts to. The offsets join the policy's
action before the action filter (in action units), like the ankle term.

CoM and foot positions come from Pinocchio on the robot's own MJCF (the model of cost C2;
the MJCF foot sites are Pinocchio frames), so the policy node computes the same term from a
RobotState as the training fleet does.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from sdac_ros.task.com import CenterOfMass
from sim_bridge.state import RobotState

__all__ = ['FootPlacement', 'placement_axis_signs']

#: smallest |∂(foot position)/∂q| (m/rad) at the standing pose for a placement joint
_MIN_LEVER = 1e-3


def placement_axis_signs(spec) -> tuple[np.ndarray, np.ndarray]:
    """(s^x, s^y), each (n_legs,) of ±1: the sign of ∂x_foot/∂q of each leg's placement
    pitch joint and of ∂y_foot/∂q of its roll joint, at the standing pose (base level, world
    axes = base axes), by central differences. ValueError when a joint barely moves its foot
    that way (|∂/∂q| < 1 mm/rad)."""
    from sdac_ros.task.trajectory import posed_model

    mj, data, place, _ = posed_model(spec)
    q0 = np.asarray(spec.default_q, dtype=np.float64)
    sites = [mj.site(s).id for s in spec.foot_sites]
    pitch, roll = spec.placement_joints
    h = 1e-4
    signs = []
    for joints, axis in ((pitch, 0), (roll, 1)):
        s = np.zeros(len(joints))
        for leg, j in enumerate(joints):
            pos = []
            for dq in (h, -h):
                q = q0.copy()
                q[j] += dq
                place(q)
                pos.append(data.site_xpos[sites[leg], axis])
            slope = (pos[0] - pos[1]) / (2 * h)
            if abs(slope) < _MIN_LEVER:
                raise ValueError(f'placement joint {spec.joint_names[j]} moves the foot of '
                                 f'leg {spec.leg_names[leg]} by {slope:.2e} m/rad along '
                                 f'{"xy"[axis]}: it cannot place that foot')
            s[leg] = np.sign(slope)
        signs.append(s)
    return signs[0], signs[1]


class FootPlacement:
    """The placement term's joint offsets for robots of one kind (see the module docstring).

    Args:
        spec: the robot; needs `placement_joints` (robot YAML).
        gains: (c_d rad/m, k_vy rad·s/m, k_φ rad/rad).
    """

    def __init__(self, spec, gains) -> None:
        if spec.placement_joints is None:
            raise ValueError(f'placement_gains {tuple(gains)} need the robot\'s '
                             f'placement_joints ({spec.source} has none)')
        self.gains = tuple(float(g) for g in gains)
        self.n_joints = int(spec.n_joints)
        self.pitch = np.asarray(spec.placement_joints[0], dtype=np.intp)   # (n_legs,)
        self.roll = np.asarray(spec.placement_joints[1], dtype=np.intp)    # (n_legs,)
        self.sign_x, self.sign_y = placement_axis_signs(spec)
        self.com = CenterOfMass(spec)
        model = self.com.model
        self._feet = []
        for s in spec.foot_sites:
            if not model.existFrame(s):
                raise ValueError(f'foot site {s!r} is not a frame of the Pinocchio model '
                                 f'of {spec.model_path.name}')
            self._feet.append(model.getFrameId(s))

    def positions(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """(CoM (m, 3), feet (m, n_legs, 3)), world frame, m, of the robots in `state`."""
        qpos = self.com.state_to_qpos(state)
        q = qpos[:, self.com.perm]
        model, data = self.com.model, self.com.data
        m = q.shape[0]
        com = np.empty((m, 3))
        feet = np.empty((m, len(self._feet), 3))
        for i in range(m):
            com[i] = pin.centerOfMass(model, data, q[i], False)    # also the joint placements
            for k, fid in enumerate(self._feet):
                feet[i, k] = pin.updateFramePlacement(model, data, fid).translation
        return com, feet

    def offsets(self, state: RobotState, stance: np.ndarray, roll: np.ndarray) -> np.ndarray:
        """Joint offsets (m, n), rad. stance: (m, n_legs) bool, planned contact; roll: (m,)
        base roll φ, rad."""
        c_d, k_vy, k_phi = self.gains
        com, feet = self.positions(state)
        w, x, y, z = np.asarray(state.base_quat, dtype=np.float64).T
        yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        cos, sin = np.cos(yaw), np.sin(yaw)
        # mean stance foot (the standing feet's mean where no leg is in planned contact)
        weight = stance.astype(np.float64)
        count = weight.sum(1, keepdims=True)
        weight = np.where(count > 0, weight / np.maximum(count, 1.0), 1.0 / stance.shape[1])
        foot = np.einsum('ml,mlk->mk', weight, feet[:, :, :2])
        d_x = (com[:, 0] - foot[:, 0]) * cos + (com[:, 1] - foot[:, 1]) * sin
        v = _rotate(np.asarray(state.base_quat, dtype=np.float64),
                    np.asarray(state.base_lin_vel, dtype=np.float64))   # world frame
        v_y = -sin * v[:, 0] + cos * v[:, 1]
        swing = ~stance
        out = np.zeros((stance.shape[0], self.n_joints))
        lateral = k_vy * v_y + k_phi * np.asarray(roll, dtype=np.float64)
        for leg in range(stance.shape[1]):
            out[:, self.pitch[leg]] += np.where(swing[:, leg],
                                                self.sign_x[leg] * c_d * d_x, 0.0)
            out[:, self.roll[leg]] += np.where(swing[:, leg],
                                               self.sign_y[leg] * lateral, 0.0)
        return out


def _rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(quat) v for batches: quat (m, 4) (w, x, y, z), v (m, 3) base frame → world."""
    w, x, y, z = quat.T
    vx, vy, vz = v.T
    return np.stack([
        (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y - w * z) * vy + 2 * (x * z + w * y) * vz,
        2 * (x * y + w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z - w * x) * vz,
        2 * (x * z - w * y) * vx + 2 * (y * z + w * x) * vy + (1 - 2 * (x * x + y * y)) * vz,
    ], axis=1)
