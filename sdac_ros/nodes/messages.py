"""Pure conversions between the core's numpy data and ROS 2 messages (no node, no spinning).

Every node of the project converts through this module; the tests exercise it without DDS.

State topics (written by sim_bridge_node or a robot driver; the RobotState → message half
lives in `sim_bridge.node` because sim_bridge never imports sdac_ros, and is re-exported here):

* `/joint_states` sensor_msgs/JointState: position (rad), velocity (rad/s), effort (N·m).
* `/imu/data` sensor_msgs/Imu: orientation world ← base, angular velocity in the base frame.
* `/odom` nav_msgs/Odometry odom → base_link: pose in odom, twist in the child frame base_link.
* `/foot_contacts` sensor_msgs/JointState: name = foot names, position 1.0 = contact / 0.0 =
  none, effort = normal contact force (N, may be empty when unknown), velocity empty.

`/joint_commands` sensor_msgs/JointState: name = joint names, position = PD targets (rad);
header.stamp = the stamp of the state the targets were computed from (lockstep handshake).

`/sdac/transitions` std_msgs/Float32MultiArray, one chunk of L consecutive transitions of one
actor, row-major (L, W) float32 data, `data_offset = 0`, and exactly three dimensions::

    dim[0]  label 'steps'                                   size L       stride L·W
    dim[1]  label 'obs:D|action:A|mu_logp:1|reward:1|costs:K|terminated:1|truncated:1|next_obs:D'
                                                            size W       stride W
    dim[2]  label 'actor_id:<int>'                          size 1       stride 1

W = 2·D + A + K + 4. Columns follow the dim[1] label left to right: obs s_t (normalisation is
the learner's job: raw observation), action a_t ∈ [−1, 1]^A (the sampled, stochastic action),
mu_logp = log μ(a_t|s_t) of the behaviour policy, reward r_t, costs c_t (K), terminated and
truncated (0.0 / 1.0; truncated rows bootstrap from next_obs), next_obs s_{t+1} (for a truncated
row: the last observation of the ended episode). Rows of one chunk are consecutive steps of one
actor and may span an episode end. `unpack_transitions` raises ValueError on any other layout.

`/sdac/policy_weights` std_msgs/UInt8MultiArray: data = the bytes of a safetensors file
(`Policy.to_bytes()`), dims::

    dim[0]  label 'safetensors'     size = number of bytes   stride = number of bytes
    dim[1]  label 'version:<int>'   size 1                   stride 1   (learner update count)

QoS: state and command topics `STATE_QOS` (reliable, keep last 10); transitions
`TRANSITIONS_QOS` (reliable, keep last 100); weights `WEIGHTS_QOS` (reliable, transient local,
keep last 1: a late policy_node gets the latest weights) — publisher and subscriber must both
use WEIGHTS_QOS (a transient-local subscription does not match a volatile publisher).
"""
from __future__ import annotations

import array
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float32MultiArray, MultiArrayDimension, UInt8MultiArray

from sim_bridge.node import (LEVELS, STATE_QOS, StateMsgs, clock_msg, command_to_twist,
                             diagnostic_array, diagnostic_status, foot_contacts_msg, imu_msg,
                             joint_state_msg, odom_msg, state_to_msgs, targets_from_msg,
                             time_msg, time_to_ns, time_to_sec)
from sim_bridge.state import RobotState

__all__ = [
    # re-exported from sim_bridge.node (STATE_QOS: state topics and /joint_commands)
    'LEVELS', 'STATE_QOS', 'StateMsgs', 'clock_msg', 'command_to_twist', 'diagnostic_array',
    'diagnostic_status', 'foot_contacts_msg', 'imu_msg', 'joint_state_msg', 'odom_msg',
    'state_to_msgs', 'targets_from_msg', 'time_msg', 'time_to_ns', 'time_to_sec',
    # defined here
    'TRANSITIONS_QOS', 'WEIGHTS_QOS', 'msgs_to_state', 'targets_to_msg',
    'CommandCheck', 'twist_to_command', 'TRANSITION_FIELDS', 'transition_widths',
    'transitions_label', 'pack_transitions', 'unpack_transitions', 'pack_weights',
    'unpack_weights', 'diagnostic_statuses',
]

#: /sdac/transitions (every chunk matters to the learner)
TRANSITIONS_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST)
#: /sdac/policy_weights, publisher and subscriber (latched: the latest weights only)
WEIGHTS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         history=HistoryPolicy.KEEP_LAST)


# ---------------------------------------------------------------------------------------------
# State messages → RobotState
# ---------------------------------------------------------------------------------------------
def _reorder(names: Sequence[str], values: Sequence[float], expected: Sequence[str],
             what: str) -> np.ndarray:
    """values (given in the order `names`) reordered to `expected`; ValueError on mismatch."""
    names = list(names)
    vals = np.array(values, dtype=np.float64)
    if len(vals) != len(names):
        raise ValueError(f'{what}: {len(names)} names but {len(vals)} values')
    if names != list(expected):
        if len(set(names)) != len(names) or set(names) != set(expected):
            raise ValueError(f'{what}: names {names} do not match the expected '
                             f'{list(expected)}')
        order = {n: k for k, n in enumerate(names)}
        vals = vals[[order[n] for n in expected]]
    if not np.isfinite(vals).all():
        raise ValueError(f'{what} contains NaN/inf: {vals}')
    return vals


def msgs_to_state(joint_states: JointState, imu: Imu, odom: Odometry, foot_contacts: JointState,
                  joint_names: Sequence[str], foot_names: Sequence[str],
                  require_effort: bool = False) -> RobotState:
    """A RobotState with N = 1 from the four state messages.

    Orientation and angular velocity come from the IMU, position and linear velocity from the
    odometry (twist in the base frame). Joint and foot names may come in any order; they are
    reordered to `joint_names` / `foot_names`. An empty effort gives zero torques unless
    `require_effort` (then ValueError). Wrong names, lengths or NaN/inf raise ValueError.
    """
    q = _reorder(joint_states.name, joint_states.position, joint_names, 'joint_states.position')
    qd = _reorder(joint_states.name, joint_states.velocity, joint_names, 'joint_states.velocity')
    if len(joint_states.effort) == 0 and not require_effort:
        tau = np.zeros(len(joint_names))
    else:
        tau = _reorder(joint_states.name, joint_states.effort, joint_names,
                       'joint_states.effort')
    contact = _reorder(foot_contacts.name, foot_contacts.position, foot_names,
                       'foot_contacts.position') > 0.5
    o = imu.orientation
    quat = np.array([o.w, o.x, o.y, o.z], dtype=np.float64)     # ROS (x, y, z, w) → (w, x, y, z)
    norm = float(np.linalg.norm(quat))
    if not np.isfinite(norm) or abs(norm - 1.0) > 1e-3:
        raise ValueError(f'imu orientation is not a unit quaternion: {quat} (norm {norm})')
    w = imu.angular_velocity
    ang_vel = np.array([w.x, w.y, w.z], dtype=np.float64)         # rad/s, base frame
    p = odom.pose.pose.position
    pos = np.array([p.x, p.y, p.z], dtype=np.float64)             # m, odom frame
    v = odom.twist.twist.linear
    lin_vel = np.array([v.x, v.y, v.z], dtype=np.float64)         # m/s, base frame
    for name, arr in (('imu.angular_velocity', ang_vel), ('odom.pose.position', pos),
                      ('odom.twist.linear', lin_vel)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'{name} contains NaN/inf: {arr}')
    return RobotState(
        base_pos=pos[None], base_quat=(quat / norm)[None], base_lin_vel=lin_vel[None],
        base_ang_vel=ang_vel[None], joint_pos=q[None], joint_vel=qd[None],
        joint_torque=tau[None], foot_contact=contact[None])


# ---------------------------------------------------------------------------------------------
# Joint targets → /joint_commands
# ---------------------------------------------------------------------------------------------
def targets_to_msg(q_target: np.ndarray, joint_names: Sequence[str], stamp: Time,
                   out: JointState | None = None) -> JointState:
    """/joint_commands: names + target positions (rad); ValueError on NaN/inf or wrong size.

    `out`: a message to fill in place of a new one."""
    q = np.asarray(q_target, dtype=np.float64).reshape(-1)
    if q.shape != (len(joint_names),):
        raise ValueError(f'q_target has {q.size} values for {len(joint_names)} joints')
    if not np.all(np.isfinite(q)):
        raise ValueError(f'q_target contains NaN/inf: {q}')
    msg = JointState() if out is None else out
    msg.header.stamp = stamp
    msg.name = list(joint_names)
    msg.position = array.array('d', q.tobytes())
    return msg


# ---------------------------------------------------------------------------------------------
# /cmd_vel → command
# ---------------------------------------------------------------------------------------------
@dataclass
class CommandCheck:
    """The result of validating a /cmd_vel Twist."""

    #: (3,) float64 [vx m/s, vy m/s, wz rad/s] to follow, or None when the message is dropped
    command: np.ndarray | None
    #: empty when the message was used as is; else why it was clamped or dropped (for a
    #: throttled warning)
    reason: str = ''

    @property
    def dropped(self) -> bool:
        return self.command is None


_COMMAND_KEYS = ('vx', 'vy', 'wz')


def twist_to_command(msg: Twist, ranges: Mapping[str, Sequence[float]],
                     out_of_range: str = 'clamp') -> CommandCheck:
    """Validate a Twist against `ranges` {'vx': (lo, hi), 'vy': ..., 'wz': ...}.

    NaN/inf in any of the six fields → dropped. A value past its range → clamped to the range
    (`out_of_range='clamp'`) or the message dropped (`'drop'`). linear.z, angular.x and
    angular.y are ignored (a planar velocity command).
    """
    if out_of_range not in ('clamp', 'drop'):
        raise ValueError(f"out_of_range must be 'clamp' or 'drop', got {out_of_range!r}")
    for key in _COMMAND_KEYS:
        if key not in ranges:
            raise KeyError(f'command ranges have no {key!r} entry: {dict(ranges)}')
    every = (msg.linear.x, msg.linear.y, msg.linear.z,
             msg.angular.x, msg.angular.y, msg.angular.z)
    if not all(np.isfinite(every)):
        return CommandCheck(None, f'dropped /cmd_vel with NaN/inf: linear {every[:3]}, '
                                  f'angular {every[3:]}')
    cmd = np.array([msg.linear.x, msg.linear.y, msg.angular.z], dtype=np.float64)
    lo = np.array([float(ranges[k][0]) for k in _COMMAND_KEYS])
    hi = np.array([float(ranges[k][1]) for k in _COMMAND_KEYS])
    out = (cmd < lo) | (cmd > hi)
    if not out.any():
        return CommandCheck(cmd)
    detail = ', '.join(f'{k} {cmd[j]:.3g} not in [{lo[j]:.3g}, {hi[j]:.3g}]'
                       for j, k in enumerate(_COMMAND_KEYS) if out[j])
    if out_of_range == 'drop':
        return CommandCheck(None, f'dropped /cmd_vel: {detail}')
    return CommandCheck(np.clip(cmd, lo, hi), f'clamped /cmd_vel: {detail}')


# ---------------------------------------------------------------------------------------------
# /sdac/transitions
# ---------------------------------------------------------------------------------------------
#: column groups of a transition row, in order (width: D = obs_dim, A = act_dim, K = costs)
TRANSITION_FIELDS = ('obs', 'action', 'mu_logp', 'reward', 'costs', 'terminated', 'truncated',
                     'next_obs')
_FLAG_FIELDS = ('terminated', 'truncated')
_SCALAR_FIELDS = ('mu_logp', 'reward', 'terminated', 'truncated')


def transition_widths(obs_dim: int, act_dim: int, num_costs: int) -> dict[str, int]:
    """Field → number of columns, in row order."""
    for name, v in (('obs_dim', obs_dim), ('act_dim', act_dim), ('num_costs', num_costs)):
        if int(v) < 1:
            raise ValueError(f'{name} must be ≥ 1, got {v}')
    widths = {'obs': obs_dim, 'action': act_dim, 'mu_logp': 1, 'reward': 1, 'costs': num_costs,
              'terminated': 1, 'truncated': 1, 'next_obs': obs_dim}
    return {k: int(widths[k]) for k in TRANSITION_FIELDS}


def transitions_label(obs_dim: int, act_dim: int, num_costs: int) -> str:
    """The dim[1] label, e.g. 'obs:119|action:12|mu_logp:1|...|next_obs:119'."""
    return '|'.join(f'{k}:{w}' for k, w in transition_widths(obs_dim, act_dim, num_costs).items())


def pack_transitions(actor_id: int, arrays: Mapping[str, np.ndarray]) -> Float32MultiArray:
    """A chunk of L transitions of actor `actor_id` → Float32MultiArray (layout above).

    arrays: 'obs' (L, D), 'action' (L, A), 'mu_logp' (L,), 'reward' (L,), 'costs' (L, K),
    'terminated' (L,) bool, 'truncated' (L,) bool, 'next_obs' (L, D). ValueError on a missing
    key, inconsistent shapes or NaN/inf.
    """
    actor_id = int(actor_id)
    if actor_id < 0:
        raise ValueError(f'actor_id must be ≥ 0, got {actor_id}')
    missing = [k for k in TRANSITION_FIELDS if k not in arrays]
    if missing:
        raise ValueError(f'transitions are missing {missing}')
    cols = {}
    for k in TRANSITION_FIELDS:
        a = np.asarray(arrays[k])
        if k in _SCALAR_FIELDS and a.ndim == 1:
            a = a[:, None]
        if a.ndim != 2:
            raise ValueError(f"transitions['{k}'] must be (L, width), got shape {a.shape}")
        cols[k] = a.astype(np.float32)
    steps = cols['obs'].shape[0]
    if steps < 1:
        raise ValueError('a transitions chunk needs at least one step')
    bad = {k: c.shape for k, c in cols.items() if c.shape[0] != steps}
    if bad:
        raise ValueError(f'transitions have {steps} steps in obs but {bad}')
    widths = transition_widths(cols['obs'].shape[1], cols['action'].shape[1],
                               cols['costs'].shape[1])
    wrong = {k: c.shape[1] for k, c in cols.items() if c.shape[1] != widths[k]}
    if wrong:
        raise ValueError(f'transition widths {wrong} do not match {widths}')
    rows = np.concatenate([cols[k] for k in TRANSITION_FIELDS], axis=1)   # (L, W)
    if not np.all(np.isfinite(rows)):
        bad_cols = sorted({k for k in TRANSITION_FIELDS if not np.all(np.isfinite(cols[k]))})
        raise ValueError(f'transitions contain NaN/inf in {bad_cols}')
    width = rows.shape[1]
    msg = Float32MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label='steps', size=steps, stride=steps * width),
        MultiArrayDimension(label=transitions_label(*(widths[k] for k in
                                                      ('obs', 'action', 'costs'))),
                            size=width, stride=width),
        MultiArrayDimension(label=f'actor_id:{actor_id}', size=1, stride=1),
    ]
    msg.layout.data_offset = 0
    msg.data = array.array('f', np.ascontiguousarray(rows).tobytes())
    return msg


def unpack_transitions(msg: Float32MultiArray, obs_dim: int, act_dim: int,
                       num_costs: int) -> tuple[int, dict[str, np.ndarray]]:
    """(actor_id, {field: (L, ...) array}) from a transitions message.

    Float fields come back float32 ((L,) for mu_logp and reward, (L, width) for the others),
    terminated / truncated as (L,) bool. ValueError on a layout that does not match
    (obs_dim, act_dim, num_costs), a wrong data length, NaN/inf or non-0/1 flags.
    """
    dims = list(msg.layout.dim)
    if len(dims) != 3:
        raise ValueError(f'transitions layout must have 3 dims (steps, fields, actor_id), '
                         f'got {len(dims)}: {[d.label for d in dims]}')
    expected = transitions_label(obs_dim, act_dim, num_costs)
    widths = transition_widths(obs_dim, act_dim, num_costs)
    width = sum(widths.values())
    steps = int(dims[0].size)
    if dims[0].label != 'steps' or steps < 1:
        raise ValueError(f"dim[0] must be 'steps' with size ≥ 1, got "
                         f"{dims[0].label!r} size {steps}")
    if dims[1].label != expected:
        raise ValueError(f'transition fields {dims[1].label!r} do not match {expected!r}')
    if dims[1].size != width or dims[1].stride != width or dims[0].stride != steps * width:
        raise ValueError(f'transition sizes/strides (L {steps}, W {dims[1].size}, strides '
                         f'{dims[0].stride}, {dims[1].stride}) do not match width {width}')
    label = dims[2].label
    if not label.startswith('actor_id:') or not label[len('actor_id:'):].isdigit():
        raise ValueError(f"dim[2] label must be 'actor_id:<int>', got {label!r}")
    actor_id = int(label[len('actor_id:'):])
    if msg.layout.data_offset != 0:
        raise ValueError(f'transitions data_offset must be 0, got {msg.layout.data_offset}')
    if isinstance(msg.data, array.array) and msg.data.typecode == 'f':
        flat = np.frombuffer(msg.data, dtype=np.float32)
    else:
        flat = np.asarray(msg.data, dtype=np.float32)
    if flat.size != steps * width:
        raise ValueError(f'transitions data has {flat.size} values, layout says '
                         f'{steps} × {width} = {steps * width}')
    rows = flat.reshape(steps, width)
    if not np.all(np.isfinite(rows)):
        raise ValueError('transitions data contains NaN/inf')
    out: dict[str, np.ndarray] = {}
    col = 0
    for k, w in widths.items():
        block = rows[:, col:col + w]
        col += w
        if k in _FLAG_FIELDS:
            flag = block[:, 0]
            if not np.all((flag == 0.0) | (flag == 1.0)):
                raise ValueError(f"transitions '{k}' must be 0 or 1, got {np.unique(flag)}")
            out[k] = flag == 1.0
        elif k in _SCALAR_FIELDS:
            out[k] = block[:, 0].copy()
        else:
            out[k] = block.copy()
    return actor_id, out


# ---------------------------------------------------------------------------------------------
# /sdac/policy_weights
# ---------------------------------------------------------------------------------------------
def _check_safetensors(blob: bytes) -> None:
    """ValueError unless `blob` starts like a safetensors file (u64 header length + JSON)."""
    if len(blob) < 10:
        raise ValueError(f'weights payload of {len(blob)} bytes is not a safetensors file')
    header = int.from_bytes(blob[:8], 'little')
    if header < 2 or 8 + header > len(blob) or blob[8:9] != b'{':
        raise ValueError(f'weights payload is not a safetensors file (header length {header}, '
                         f'{len(blob)} bytes)')


def pack_weights(blob: bytes, version: int = 0) -> UInt8MultiArray:
    """UInt8MultiArray carrying the bytes of a safetensors file; `version` ≥ 0 (update count)."""
    blob = bytes(blob)
    _check_safetensors(blob)
    version = int(version)
    if version < 0:
        raise ValueError(f'weights version must be ≥ 0, got {version}')
    msg = UInt8MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label='safetensors', size=len(blob), stride=len(blob)),
        MultiArrayDimension(label=f'version:{version}', size=1, stride=1),
    ]
    msg.layout.data_offset = 0
    msg.data = blob
    return msg


def unpack_weights(msg: UInt8MultiArray) -> tuple[bytes, int]:
    """(safetensors bytes, version) from a weights message; ValueError on a wrong layout."""
    dims = list(msg.layout.dim)
    if len(dims) != 2 or dims[0].label != 'safetensors' or not dims[1].label.startswith(
            'version:') or not dims[1].label[len('version:'):].isdigit():
        raise ValueError(f"weights layout must be ['safetensors', 'version:<int>'], got "
                         f'{[d.label for d in dims]}')
    data = msg.data
    blob = data.tobytes() if isinstance(data, array.array) else bytes(data)
    if len(blob) != dims[0].size:
        raise ValueError(f'weights data has {len(blob)} bytes, layout says {dims[0].size}')
    _check_safetensors(blob)
    return blob, int(dims[1].label[len('version:'):])


# ---------------------------------------------------------------------------------------------
# Diagnostics (reading side; `diagnostic_array` builds one)
# ---------------------------------------------------------------------------------------------
_LEVEL_NAMES = {v: k for k, v in LEVELS.items()}


def diagnostic_statuses(msg: DiagnosticArray) -> dict[str, tuple[str, str, dict[str, str]]]:
    """status name → (level name 'ok'|'warn'|'error'|'stale', message, {key: value})."""
    out = {}
    for s in msg.status:
        level = s.level if isinstance(s.level, bytes) else bytes([int(s.level)])
        out[s.name] = (_LEVEL_NAMES.get(level, repr(level)), s.message,
                       {kv.key: kv.value for kv in s.values})
    return out

