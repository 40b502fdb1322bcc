"""Time series of one robot from recorded messages (no rclpy; rosbags or rclpy message
objects alike: only field access is used).

The four state topics of sim_bridge_node (or a robot driver) carry one header stamp per
state; samples are joined on that stamp, so every sample k of a `RunSeries` is one state the
policy could act on. Commands (/cmd_vel, a Twist without a header) are held from their
receive time (the bag timestamp) to the next one.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from sim_bridge.state import RobotState

__all__ = ['RunSeries', 'stamp_ns', 'build_series', 'hold_commands', 'episode_starts', 'gait_time',
           'detect_robot', 'robot_hints', 'STATE_TOPICS']

NS_PER_S = 1_000_000_000

#: default topic names of the state, command and clock streams
STATE_TOPICS = {'joint_states': '/joint_states', 'imu': '/imu/data', 'odom': '/odom',
                'foot_contacts': '/foot_contacts', 'cmd_vel': '/cmd_vel',
                'joint_commands': '/joint_commands', 'clock': '/clock',
                'diagnostics': '/diagnostics'}


@dataclass
class RunSeries:
    """T joined state samples of one robot. Shapes: (T,), (T, 3), RobotState with N = T."""

    stamp_ns: np.ndarray       # (T,) int64 header stamp (sim time under use_sim_time), ns
    receive_ns: np.ndarray     # (T,) int64 bag (receive) time of the /odom sample, ns
    state: RobotState          # N = T; quaternion from the IMU, position/velocity from /odom
    command: np.ndarray        # (T, 3) [vx m/s, vy m/s, wz rad/s] held from /cmd_vel (0 before)
    has_command: bool          # False when the run had no /cmd_vel message at all
    has_contacts: bool         # False when /foot_contacts was not recorded (C3 unknown)
    joint_names: tuple[str, ...]
    foot_names: tuple[str, ...]

    @property
    def t(self) -> np.ndarray:
        """(T,) s since the first sample (header stamps)."""
        return (self.stamp_ns - self.stamp_ns[0]) / NS_PER_S

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])


def stamp_ns(msg: Any) -> int:
    """Header stamp of a message in ns."""
    st = msg.header.stamp
    return int(st.sec) * NS_PER_S + int(st.nanosec)


def _quat_xyzw_to_wxyz(o: Any) -> np.ndarray:
    return np.array([o.w, o.x, o.y, o.z], dtype=np.float64)


def _ordered(names: Sequence[str], values: Any, expected: Sequence[str], what: str,
             n: int) -> np.ndarray:
    """values (order `names`) in the order `expected`; zeros when empty (e.g. no effort)."""
    vals = np.asarray(values, dtype=np.float64)
    if vals.size == 0:
        return np.zeros(len(expected))
    names = list(names)
    if len(vals) != len(names):
        raise ValueError(f'{what} sample {n}: {len(names)} names but {len(vals)} values')
    index = {name: k for k, name in enumerate(names)}
    missing = [e for e in expected if e not in index]
    if missing:
        raise ValueError(f'{what} sample {n}: names {names} lack {missing}')
    return vals[[index[e] for e in expected]]


def _by_stamp(samples: list[tuple[int, Any]]) -> dict[int, tuple[int, Any]]:
    """stamp → (receive ns, message), the first message of every stamp (heartbeats repeat)."""
    out: dict[int, tuple[int, Any]] = {}
    for t_rx, msg in samples:
        out.setdefault(stamp_ns(msg), (t_rx, msg))
    return out


def build_series(topics: dict[str, list[tuple[int, Any]]], joint_names: Sequence[str],
                 foot_names: Sequence[str], names: dict[str, str] | None = None) -> RunSeries:
    """Join recorded state messages into a RunSeries.

    topics: topic → [(receive ns, message), ...] (`sdac_ros.analysis.bag.read_topics`);
    names: role → topic name overrides of STATE_TOPICS. /odom and /joint_states are required;
    without /imu/data the orientation comes from /odom; without /foot_contacts every foot
    reads 'no contact' and `has_contacts` is False. ValueError when nothing can be joined.
    """
    names = {**STATE_TOPICS, **(names or {})}
    odom = _by_stamp(topics.get(names['odom'], []))
    joints = _by_stamp(topics.get(names['joint_states'], []))
    if not odom or not joints:
        raise ValueError(f"need {names['odom']} and {names['joint_states']} messages; the run "
                         f'has {sorted(topics)}')
    imu = _by_stamp(topics.get(names['imu'], []))
    feet = _by_stamp(topics.get(names['foot_contacts'], []))
    stamps = sorted(s for s in odom if s in joints and (not imu or s in imu)
                    and (not feet or s in feet))
    if not stamps:
        raise ValueError('no state stamp is shared by the state topics (sim_bridge stamps the '
                         'four with one time); cannot join the samples')
    T, n, m = len(stamps), len(joint_names), len(foot_names)
    pos, quat = np.zeros((T, 3)), np.zeros((T, 4))
    lin, ang = np.zeros((T, 3)), np.zeros((T, 3))
    q, qd, tau = np.zeros((T, n)), np.zeros((T, n)), np.zeros((T, n))
    contact = np.zeros((T, m), dtype=bool)
    rx = np.zeros(T, dtype=np.int64)
    for k, s in enumerate(stamps):
        rx[k], od = odom[s]
        p, v = od.pose.pose.position, od.twist.twist.linear
        pos[k] = (p.x, p.y, p.z)                                     # m, odom frame
        lin[k] = (v.x, v.y, v.z)                                     # m/s, base frame
        src = imu[s][1] if imu else None
        quat[k] = _quat_xyzw_to_wxyz(src.orientation if src else od.pose.pose.orientation)
        w = src.angular_velocity if src else od.twist.twist.angular  # rad/s, base frame
        ang[k] = (w.x, w.y, w.z)
        js = joints[s][1]
        q[k] = _ordered(js.name, js.position, joint_names, 'joint_states.position', k)
        qd[k] = _ordered(js.name, js.velocity, joint_names, 'joint_states.velocity', k)
        tau[k] = _ordered(js.name, js.effort, joint_names, 'joint_states.effort', k)
        if feet:
            fc = feet[s][1]
            contact[k] = _ordered(fc.name, fc.position, foot_names, 'foot_contacts', k) > 0.5
    norm = np.linalg.norm(quat, axis=1, keepdims=True)
    quat = quat / np.where(norm > 0, norm, 1.0)
    state = RobotState(base_pos=pos, base_quat=quat, base_lin_vel=lin, base_ang_vel=ang,
                       joint_pos=q, joint_vel=qd, joint_torque=tau, foot_contact=contact)
    cmd_msgs = topics.get(names['cmd_vel'], [])
    command = hold_commands(rx, cmd_msgs)
    return RunSeries(stamp_ns=np.asarray(stamps, dtype=np.int64), receive_ns=rx, state=state,
                     command=command, has_command=bool(cmd_msgs), has_contacts=bool(feet),
                     joint_names=tuple(joint_names), foot_names=tuple(foot_names))


def hold_commands(receive_ns: np.ndarray, cmd_msgs: list[tuple[int, Any]]) -> np.ndarray:
    """(T, 3) [vx, vy, wz]: the latest Twist received at or before each sample (zero-order
    hold on receive time; zeros before the first command)."""
    out = np.zeros((len(receive_ns), 3))
    if not cmd_msgs:
        return out
    cmd_t = np.array([t for t, _ in cmd_msgs], dtype=np.int64)
    order = np.argsort(cmd_t, kind='stable')
    cmd_t = cmd_t[order]
    values = np.array([(m.linear.x, m.linear.y, m.angular.z) for _, m in cmd_msgs])[order]
    idx = np.searchsorted(cmd_t, receive_ns, side='right') - 1       # latest command ≤ t
    ok = idx >= 0
    out[ok] = values[idx[ok]]
    return out


def episode_starts(stamps: np.ndarray, base_pos: np.ndarray, max_gap_s: float = 0.5,
                   max_jump_m: float = 0.3) -> np.ndarray:
    """Indices where an episode (and the policy's gait clock) starts: 0, after a stamp gap
    longer than `max_gap_s` (the policy restarts its controller after a pause), and where the
    base jumps more than `max_jump_m` between two samples (a simulator reset). (E,) int."""
    dt = np.diff(stamps) / NS_PER_S
    jump = np.linalg.norm(np.diff(base_pos, axis=0), axis=1)
    cut = np.flatnonzero((dt > max_gap_s) | (jump > max_jump_m)) + 1
    return np.concatenate([[0], cut]).astype(np.int64)


def gait_time(stamps: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """(T,) s since the start of each sample's episode: the policy's gait clock
    t = stamp − stamp of the episode's first state."""
    t = np.zeros(len(stamps))
    bounds = list(starts) + [len(stamps)]
    for a, b in zip(bounds[:-1], bounds[1:]):
        t[a:b] = (stamps[a:b] - stamps[a]) / NS_PER_S
    return t


def detect_robot(joint_names: Sequence[str], hints: Sequence[str] = ()):
    """The RobotSpec of the known robot whose joint names are exactly these.

    hints: robot names seen in the run (e.g. the hardware_id of /diagnostics statuses); when
    several robots share the joint names, the one hinted is taken. KeyError when none or
    several (unhinted) match: pass the robot explicitly then.
    """
    from sim_bridge.robot import known_robots, load_robot

    wanted = set(joint_names)
    matches = []
    for name in known_robots():
        spec = load_robot(name)
        if set(spec.joint_names) == wanted:
            matches.append(spec)
    hinted = [s for s in matches if s.name in set(hints)]
    if len(hinted) == 1:
        return hinted[0]
    if len(matches) != 1:
        raise KeyError(f'joint names {sorted(wanted)} match {len(matches)} known robots '
                       f'({[s.name for s in matches]}); name the robot (--robot)')
    return matches[0]


def robot_hints(diagnostics: list[tuple[int, Any]]) -> list[str]:
    """Robot names named by /diagnostics statuses (hardware_id), most frequent first."""
    counts: dict[str, int] = {}
    for _, msg in diagnostics:
        for status in msg.status:
            if status.hardware_id:
                counts[status.hardware_id] = counts.get(status.hardware_id, 0) + 1
    return sorted(counts, key=lambda k: -counts[k])
