"""sim_bridge_node: MuJoCo physics of one robot behind ROS 2 topics.

The module has two parts:

1. Pure message conversion of a `RobotState` (no node, no spinning; unit-tested). The ROS side
   of the project (`sdac_ros.nodes.messages`) re-exports these functions, because sim_bridge
   never imports sdac_ros while sdac_ros may import sim_bridge.
2. `SimBridgeNode`: one robot (a `Fleet` with N = 1) stepped in lockstep with the policy or
   in real time, publishing its state, `/clock` and its fall state on `/diagnostics`.

State messages (all stamped with the same sim time, frame ids are parameters):

* `/joint_states` sensor_msgs/JointState: name = the robot's joint names (action order),
  position (rad), velocity (rad/s), effort (N·m, actuator torque at the last physics step).
* `/imu/data` sensor_msgs/Imu, frame base_link: orientation world ← base, angular velocity in
  the base frame (rad/s). No linear acceleration: `linear_acceleration_covariance[0] = -1`
  (the sensor_msgs convention for "not provided").
* `/odom` nav_msgs/Odometry, odom → base_link: pose of the base in the odom (= world) frame,
  twist (linear m/s, angular rad/s) in the child frame base_link.
* `/foot_contacts` sensor_msgs/JointState: name = foot names (the robot's leg names),
  position = 1.0 in contact / 0.0 not, effort = normal contact force on that foot (N);
  velocity is empty.
"""
from __future__ import annotations

import array
import os
import time
from typing import NamedTuple, Sequence

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock as Clock_
from rclpy.clock import ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool, Trigger

from sim_bridge.state import RobotState

__all__ = [
    'StateMsgs', 'time_msg', 'time_to_ns', 'time_to_sec', 'clock_msg', 'state_to_msgs',
    'joint_state_msg', 'imu_msg', 'odom_msg', 'foot_contacts_msg', 'command_to_twist',
    'targets_from_msg', 'diagnostic_status', 'diagnostic_array', 'LEVELS', 'STATE_QOS',
    'SimBridgeNode', 'spin_node', 'main',
]

NS_PER_S = 1_000_000_000

#: diagnostic level names → diagnostic_msgs/DiagnosticStatus byte levels
LEVELS = {
    'ok': DiagnosticStatus.OK, 'warn': DiagnosticStatus.WARN,
    'error': DiagnosticStatus.ERROR, 'stale': DiagnosticStatus.STALE,
}


# ---------------------------------------------------------------------------------------------
# Time
# ---------------------------------------------------------------------------------------------
def time_msg(t_ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds (≥ 0)."""
    t_ns = int(t_ns)
    if t_ns < 0:
        raise ValueError(f'time must be non-negative, got {t_ns} ns')
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def time_to_ns(stamp: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def time_to_sec(stamp: Time) -> float:
    """Seconds (float) of a builtin_interfaces/Time."""
    return time_to_ns(stamp) / NS_PER_S


def clock_msg(t_ns: int) -> Clock:
    """rosgraph_msgs/Clock carrying sim time t_ns (nanoseconds)."""
    return Clock(clock=time_msg(t_ns))


# ---------------------------------------------------------------------------------------------
# RobotState → state messages
# ---------------------------------------------------------------------------------------------
_NO_ESTIMATE = np.array([-1.0] + [0.0] * 8)   # covariance[0] = -1: quantity not provided


class StateMsgs(NamedTuple):
    """The four state messages of one robot at one instant."""

    joint_states: JointState
    imu: Imu
    odom: Odometry
    foot_contacts: JointState


def _finite(name: str, values: np.ndarray) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise ValueError(f'{name} contains NaN/inf: {arr}')
    return arr


def _doubles(values: np.ndarray) -> array.array:
    """A float64 sequence for a message field (array.array skips the per-element checks)."""
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


def joint_state_msg(state: RobotState, i: int, stamp: Time, joint_names: Sequence[str],
                    out: JointState | None = None) -> JointState:
    """/joint_states of robot i: position (rad), velocity (rad/s), effort (N·m).

    `out`: a message to fill in place of a new one (message construction is slow in Python).
    """
    msg = JointState() if out is None else out
    msg.header.stamp = stamp
    msg.name = list(joint_names)
    msg.position = _doubles(_finite('joint_pos', state.joint_pos[i]))
    msg.velocity = _doubles(_finite('joint_vel', state.joint_vel[i]))
    msg.effort = _doubles(_finite('joint_torque', state.joint_torque[i]))
    return msg


def imu_msg(state: RobotState, i: int, stamp: Time, frame_id: str = 'base_link',
            out: Imu | None = None) -> Imu:
    """/imu/data of robot i: orientation world ← base (x, y, z, w), angular velocity (base)."""
    msg = Imu() if out is None else out
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    w, x, y, z = _finite('base_quat', state.base_quat[i])      # (w, x, y, z) → ROS (x, y, z, w)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
    wx, wy, wz = _finite('base_ang_vel', state.base_ang_vel[i])  # rad/s, base frame
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = wx, wy, wz
    msg.linear_acceleration_covariance = _NO_ESTIMATE             # no linear acceleration
    return msg


def odom_msg(state: RobotState, i: int, stamp: Time, odom_frame: str = 'odom',
             base_frame: str = 'base_link', out: Odometry | None = None) -> Odometry:
    """/odom of robot i: pose in the odom frame, twist in the child (base) frame."""
    msg = Odometry() if out is None else out
    msg.header.stamp = stamp
    msg.header.frame_id = odom_frame
    msg.child_frame_id = base_frame
    px, py, pz = _finite('base_pos', state.base_pos[i])          # m, world = odom frame
    msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = px, py, pz
    w, x, y, z = _finite('base_quat', state.base_quat[i])
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = x, y, z, w
    vx, vy, vz = _finite('base_lin_vel', state.base_lin_vel[i])  # m/s, base frame
    msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z = vx, vy, vz
    wx, wy, wz = _finite('base_ang_vel', state.base_ang_vel[i])  # rad/s, base frame
    msg.twist.twist.angular.x, msg.twist.twist.angular.y, msg.twist.twist.angular.z = wx, wy, wz
    return msg


def foot_contacts_msg(state: RobotState, i: int, stamp: Time, foot_names: Sequence[str],
                      foot_force: np.ndarray | None = None,
                      out: JointState | None = None) -> JointState:
    """/foot_contacts of robot i: position 1.0/0.0 = contact, effort = normal force (N).

    `foot_force` (n_legs,) N; None leaves effort empty (force unknown).
    """
    contact = np.asarray(state.foot_contact[i], dtype=bool)
    if contact.shape != (len(foot_names),):
        raise ValueError(f'foot_contact has shape {contact.shape}, expected '
                         f'({len(foot_names)},) for feet {list(foot_names)}')
    msg = JointState() if out is None else out
    msg.header.stamp = stamp
    msg.name = list(foot_names)
    msg.position = _doubles(contact)
    if foot_force is not None:
        force = _finite('foot_force', foot_force)
        if force.shape != contact.shape:
            raise ValueError(f'foot_force has shape {force.shape}, expected {contact.shape}')
        msg.effort = _doubles(force)
    else:
        msg.effort = array.array('d')
    return msg


def state_to_msgs(state: RobotState, i: int, stamp: Time, joint_names: Sequence[str],
                  foot_names: Sequence[str], foot_force: np.ndarray | None = None,
                  odom_frame: str = 'odom', base_frame: str = 'base_link',
                  out: StateMsgs | None = None) -> StateMsgs:
    """The four state messages of robot i of a batched `RobotState`, all with one stamp.

    `out`: messages to fill in place (a publisher may reuse them: publish() serialises).
    """
    if state.joint_pos.shape[1] != len(joint_names):
        raise ValueError(f'state has {state.joint_pos.shape[1]} joints, '
                         f'{len(joint_names)} names given')
    js, imu, odom, feet = out if out is not None else (None, None, None, None)
    return StateMsgs(
        joint_state_msg(state, i, stamp, joint_names, js),
        imu_msg(state, i, stamp, base_frame, imu),
        odom_msg(state, i, stamp, odom_frame, base_frame, odom),
        foot_contacts_msg(state, i, stamp, foot_names, foot_force, feet),
    )


# ---------------------------------------------------------------------------------------------
# Commands and targets
# ---------------------------------------------------------------------------------------------
def command_to_twist(command: Sequence[float]) -> Twist:
    """geometry_msgs/Twist from a command (vx m/s, vy m/s, wz rad/s) in the base frame."""
    vx, vy, wz = (float(c) for c in command)
    msg = Twist()
    msg.linear.x, msg.linear.y, msg.angular.z = vx, vy, wz
    return msg


def targets_from_msg(msg: JointState, joint_names: Sequence[str]) -> np.ndarray:
    """Joint targets (n,) rad in the robot's joint order from a /joint_commands JointState.

    The names must be exactly the robot's joint names (any order, no duplicates) and every
    position finite; anything else raises ValueError naming the problem (such a message must
    never reach the joints).
    """
    names = list(msg.name)
    pos = np.array(msg.position, dtype=np.float64)
    if len(names) != len(pos):
        raise ValueError(f'joint command has {len(names)} names but {len(pos)} positions')
    expected = list(joint_names)
    if names != expected:
        if len(set(names)) != len(names):
            raise ValueError(f'joint command has duplicate names: {names}')
        if set(names) != set(expected):
            missing = [n for n in expected if n not in names]
            unknown = [n for n in names if n not in expected]
            raise ValueError(f'joint command names do not match the robot: missing '
                             f'{missing}, unknown {unknown}')
        order = {n: k for k, n in enumerate(names)}
        pos = pos[[order[n] for n in expected]]
        names = expected
    if not np.isfinite(pos).all():
        bad = [names[k] for k in np.flatnonzero(~np.isfinite(pos))]
        raise ValueError(f'joint command has NaN/inf targets for {bad}')
    return pos


# ---------------------------------------------------------------------------------------------
# Diagnostics
# ---------------------------------------------------------------------------------------------
def diagnostic_status(name: str, level: str | bytes, message: str, values: dict | None = None,
                      hardware_id: str = '') -> DiagnosticStatus:
    """One diagnostic_msgs/DiagnosticStatus.

    level: 'ok' | 'warn' | 'error' | 'stale' (or a DiagnosticStatus byte level);
    values: key → value (converted with str(); floats with 6 significant digits).
    """
    if isinstance(level, str):
        if level.lower() not in LEVELS:
            raise ValueError(f'unknown diagnostic level {level!r}; use one of {list(LEVELS)}')
        level = LEVELS[level.lower()]
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [
        KeyValue(key=str(k), value=(f'{v:.6g}' if isinstance(v, float) else str(v)))
        for k, v in (values or {}).items()
    ]
    return status


def diagnostic_array(stamp: Time, name: str, level: str | bytes, message: str,
                     values: dict | None = None, hardware_id: str = '') -> DiagnosticArray:
    """diagnostic_msgs/DiagnosticArray with one status (see `diagnostic_status`); for several,
    build `DiagnosticArray(status=[diagnostic_status(...), ...])` and set header.stamp."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [diagnostic_status(name, level, message, values, hardware_id)]
    return msg


# ---------------------------------------------------------------------------------------------
# The node
# ---------------------------------------------------------------------------------------------
#: state topics and /joint_commands: reliable, keep last 10 (sdac_ros.nodes.messages re-exports)
STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                       history=HistoryPolicy.KEEP_LAST)
MODES = ('lockstep', 'realtime')
CMD_REPEAT = 25              # random mode: re-publish an unchanged command every 25 steps
COMMAND_SOURCES = ('topic', 'random')


def parameter_descriptor(description: str, lo: float | None = None, hi: float | None = None,
                         integer: bool = False, read_only: bool = False,
                         choices: Sequence[str] = ()) -> ParameterDescriptor:
    """A ParameterDescriptor with a description, an optional range and allowed values
    (shared by the nodes of sim_bridge and sdac_ros)."""
    d = ParameterDescriptor(description=description, read_only=read_only)
    if choices:
        d.additional_constraints = 'one of: ' + ', '.join(choices)
    if lo is not None and hi is not None:
        if integer:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                         to_value=float(hi), step=0.0)]
    return d


class _ContactProbe:
    """Per-foot normal contact force (N) and the viewer's MjData, from the Fleet's state.

    Recomputes the contacts of robot 0 with mj_forward on a private MjData (qpos, qvel and the
    current targets as the position actuators' ctrl), then sums the normal component of every
    contact that touches a foot geom.
    """

    def __init__(self, fleet, foot_geoms: Sequence[str]) -> None:
        import mujoco

        self._mj = mujoco
        self.model = fleet.model
        self.data = mujoco.MjData(self.model)
        self.foot_ids = np.array([self.model.geom(g).id for g in foot_geoms])
        self._f6 = np.zeros(6)

    def update(self, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """(n_legs,) N for robot 0 with generalised coordinates qpos (nq,), qvel (nv,)."""
        mj, m, d = self._mj, self.model, self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        if m.nu == ctrl.shape[0]:
            d.ctrl[:] = ctrl
        mj.mj_forward(m, d)
        force = np.zeros(len(self.foot_ids))
        for k in range(d.ncon):
            c = d.contact[k]
            for leg, gid in enumerate(self.foot_ids):
                other = c.geom2 if c.geom1 == gid else (c.geom1 if c.geom2 == gid else -1)
                if other >= 0 and m.geom_bodyid[other] == 0:     # foot against the ground
                    mj.mj_contactForce(m, d, k, self._f6)
                    force[leg] += abs(self._f6[0])     # normal component, contact frame, N
        return force


class SimBridgeNode(Node):
    """One simulated robot (Fleet with N = 1) behind the state / command topics.

    lockstep: one control step (substeps × timestep of physics) per accepted /joint_commands
    message, as fast as the graph allows, then the new state is published. A command steps the
    physics unless its stamp is older than the last published state (a late answer to an old
    state only updates the targets); unstamped (zero) commands always step. While no command
    arrives, the last state is re-published every `lockstep_heartbeat` s (same stamp) so a
    late policy can start the loop. realtime: a wall timer at control rate × realtime_factor
    steps the physics with the latest targets.
    """

    def __init__(self, **kwargs) -> None:
        super().__init__('sim_bridge_node', **kwargs)
        from sim_bridge.robot import load_robot
        from sim_bridge.simulator import Fleet

        p = self._declare_parameters()
        self.spec = spec = load_robot(p['robot'])
        self.mode, self.command_source = p['mode'], p['command_source']
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.command_source not in COMMAND_SOURCES:
            raise ValueError(f'command_source must be one of {COMMAND_SOURCES}, '
                             f'got {self.command_source!r}')
        self.control_dt_ns = int(round(spec.control_dt * NS_PER_S))       # 20 ms
        control_rate = NS_PER_S / self.control_dt_ns                        # 50 Hz
        ratio = control_rate / p['publish_rate']
        self.publish_every = int(round(ratio))
        if self.publish_every < 1 or abs(ratio - self.publish_every) > 1e-6:
            raise ValueError(f'publish_rate {p["publish_rate"]} Hz must be the control rate '
                             f'{control_rate:g} Hz divided by a whole number')
        if self.mode == 'lockstep' and self.publish_every != 1:
            raise ValueError(f'lockstep mode publishes every control step: publish_rate must '
                             f'be {control_rate:g} Hz')
        self.episode_length = p['episode_length']
        self.auto_reset = p['auto_reset']
        self.odom_frame, self.base_frame = p['odom_frame'], p['base_frame']
        self.joint_names = tuple(spec.joint_names)
        self.foot_names = tuple(spec.leg_names)
        self.rng = np.random.default_rng(p['seed'])
        self.fleet = Fleet(spec, num_envs=1, num_threads=1, seed=p['seed'])
        self.fleet.reset(None, rng=self.rng)
        self.probe = _ContactProbe(self.fleet, spec.foot_geoms)
        self.targets = np.asarray(spec.default_q, dtype=np.float64).copy()   # (n,) rad
        self.q_lower = np.asarray(spec.q_lower, dtype=np.float64)
        self.q_upper = np.asarray(spec.q_upper, dtype=np.float64)
        self._cmd_lo = np.array([spec.command_ranges[k][0] for k in ('vx', 'vy', 'wz')])
        self._cmd_hi = np.array([spec.command_ranges[k][1] for k in ('vx', 'vy', 'wz')])
        self.command = np.zeros(3)                    # random-mode command [vx, vy, wz]
        self.sim_ns = 0                               # monotonic sim time (never reset), ns
        self.steps = 0                                # control steps since start
        self.episode_steps = 0                        # control steps since the last reset
        self.resets = 0
        self.dropped_commands = 0
        self.unstable_count = 0
        self.paused = False
        self._fallen = False
        self._last_msgs: StateMsgs | None = None     # reused for every state (and heartbeats)
        self._clock_msg = Clock()
        self._cmd_sent: np.ndarray | None = None      # random command last published
        self._cmd_sent_step = 0
        self._last_publish = time.monotonic()

        self.pub_js = self.create_publisher(JointState, 'joint_states', STATE_QOS)
        self.pub_imu = self.create_publisher(Imu, 'imu/data', STATE_QOS)
        self.pub_odom = self.create_publisher(Odometry, 'odom', STATE_QOS)
        self.pub_feet = self.create_publisher(JointState, 'foot_contacts', STATE_QOS)
        self.pub_clock = self.create_publisher(Clock, 'clock', 10)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.pub_cmd = (self.create_publisher(Twist, 'cmd_vel', 10)
                        if self.command_source == 'random' else None)
        self.create_subscription(JointState, 'joint_commands', self._on_command, STATE_QOS)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)
        steady = Clock_(clock_type=ClockType.STEADY_TIME)
        if self.mode == 'realtime':
            period = spec.control_dt / p['realtime_factor']
            self.create_timer(period, self._on_realtime_tick, clock=steady)
        else:
            self._heartbeat = p['lockstep_heartbeat']
            self.create_timer(min(self._heartbeat, 0.1), self._on_heartbeat, clock=steady)
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics, clock=steady)
        self.viewer = self._open_viewer() if p['viewer'] else None
        if self.command_source == 'random':
            self._sample_command()
        self._publish_state()
        self._publish_diagnostics()
        self.get_logger().info(
            f'{spec.name}: {len(self.joint_names)} joints, mode {self.mode}, commands from '
            f'{self.command_source}, control step {spec.control_dt * 1e3:g} ms')

    # ------------------------------------------------------------------ parameters
    def _declare_parameters(self) -> dict:
        from sim_bridge.robot import known_robots

        specs = {
            'robot': ('mini_cheetah', parameter_descriptor(
                'robot name (config/robots/<robot>.yaml) or a path to a robot YAML file',
                read_only=True, choices=known_robots())),
            'mode': ('lockstep', parameter_descriptor(
                'lockstep: one control step per /joint_commands message; realtime: a wall '
                'timer steps the physics with the latest targets', read_only=True,
                choices=MODES)),
            'command_source': ('topic', parameter_descriptor(
                'topic: the user publishes /cmd_vel; random: sample the paper\'s training '
                'command per episode and publish it on cmd_vel (on change and every 0.5 s '
                'of sim time)', read_only=True,
                choices=COMMAND_SOURCES)),
            'publish_rate': (50.0, parameter_descriptor(
                'state publishing rate, Hz of sim time (control rate / k; lockstep: the '
                'control rate)', 1.0, 1000.0, read_only=True)),
            'realtime_factor': (1.0, parameter_descriptor(
                'realtime mode: sim seconds per wall second', 0.05, 20.0, read_only=True)),
            'seed': (0, parameter_descriptor('seed of the reset noise and the random commands',
                                    0, 2**31 - 1, integer=True, read_only=True)),
            'viewer': (False, parameter_descriptor(
                'open the MuJoCo passive viewer (needs a display)', read_only=True)),
            'episode_length': (500, parameter_descriptor(
                'control steps per random-command episode', 1, 1_000_000, integer=True,
                read_only=True)),
            'auto_reset': (False, parameter_descriptor(
                'reset the robot at the end of every episode_length control steps',
                read_only=True)),
            'lockstep_heartbeat': (0.5, parameter_descriptor(
                'lockstep: re-publish the last state after this many wall seconds without a '
                'command', 0.01, 60.0, read_only=True)),
            'diagnostics_period': (1.0, parameter_descriptor(
                'wall seconds between /diagnostics messages (also sent on a fall)',
                0.05, 60.0, read_only=True)),
            'odom_frame': ('odom', parameter_descriptor('frame id of /odom', read_only=True)),
            'base_frame': ('base_link', parameter_descriptor(
                'frame id of the base (odom child frame, IMU frame)', read_only=True)),
        }
        return {name: self.declare_parameter(name, default, desc).value
                for name, (default, desc) in specs.items()}

    # ------------------------------------------------------------------ physics
    def _sample_command(self) -> None:
        """The paper's training command: uniform in the robot's command ranges."""
        self.command = self.rng.uniform(self._cmd_lo, self._cmd_hi)

    def _step(self) -> None:
        """One control step with the current targets, then publish."""
        self.fleet.step(self.targets[None])
        self.sim_ns += self.control_dt_ns
        self.steps += 1
        self.episode_steps += 1
        if bool(np.asarray(self.fleet.unstable)[0]):
            self.unstable_count += 1
            self.episode_steps = 0
            self.get_logger().warning('simulation became unstable (NaN/inf); the robot was '
                                      'reset', throttle_duration_sec=1.0)
        if self.episode_steps >= self.episode_length:
            if self.auto_reset:
                self._reset()
                return
            self.episode_steps = 0
            if self.command_source == 'random':
                self._sample_command()
        if self.steps % self.publish_every == 0:
            self._publish_state()
        fallen = bool(np.asarray(self.fleet.fallen)[0])
        if fallen != self._fallen:
            self._fallen = fallen
            self._publish_diagnostics()

    def _reset(self) -> None:
        """Reset the robot (default pose + seeded noise); takes one control step of sim time."""
        self.fleet.reset(np.array([0]), rng=self.rng)
        self.targets = np.asarray(self.spec.default_q, dtype=np.float64).copy()
        self.sim_ns += self.control_dt_ns
        self.episode_steps = 0
        self.resets += 1
        if self.command_source == 'random':
            self._sample_command()
        self._publish_state()
        self._fallen = bool(np.asarray(self.fleet.fallen)[0])
        self._publish_diagnostics()

    # ------------------------------------------------------------------ publishing
    def _publish_state(self) -> None:
        stamp = time_msg(self.sim_ns)
        state = self.fleet.state()
        force = self.probe.update(np.asarray(self.fleet.qpos)[0], np.asarray(self.fleet.qvel)[0],
                                  self.targets)
        msgs = state_to_msgs(state, 0, stamp, self.joint_names, self.foot_names, force,
                             self.odom_frame, self.base_frame, out=self._last_msgs)
        self._last_msgs = msgs
        self._send(msgs)
        if self.viewer is not None:
            if self.viewer.is_running():
                self.viewer.sync()
            else:
                self.viewer = None

    def _send(self, msgs: StateMsgs) -> None:
        """/clock and the command first, /joint_states last (the policy acts on it)."""
        self._clock_msg.clock = msgs.joint_states.header.stamp
        self.pub_clock.publish(self._clock_msg)
        if self.pub_cmd is not None:
            # random commands: on every change and every CMD_REPEAT control steps (late joiners)
            if self._cmd_sent is None or not np.array_equal(self._cmd_sent, self.command) \
                    or self.steps - self._cmd_sent_step >= CMD_REPEAT:
                self.pub_cmd.publish(command_to_twist(self.command))
                self._cmd_sent, self._cmd_sent_step = self.command.copy(), self.steps
        self.pub_odom.publish(msgs.odom)
        self.pub_imu.publish(msgs.imu)
        self.pub_feet.publish(msgs.foot_contacts)
        self.pub_js.publish(msgs.joint_states)
        self._last_publish = time.monotonic()

    def _publish_diagnostics(self) -> None:
        fallen = bool(np.asarray(self.fleet.fallen)[0])
        if self.paused:
            level, text = 'warn', 'paused'
        elif fallen:
            level, text = 'error', 'fallen (frozen until reset)'
        else:
            level, text = 'ok', 'standing' if self.steps == 0 else 'running'
        values = {
            'robot': self.spec.name, 'fallen': fallen, 'paused': self.paused,
            'mode': self.mode, 'sim_time': self.sim_ns / NS_PER_S, 'steps': self.steps,
            'episode_steps': self.episode_steps, 'resets': self.resets,
            'dropped_commands': self.dropped_commands, 'unstable': self.unstable_count,
            'command': ' '.join(f'{c:.3f}' for c in self.command),
        }
        self.pub_diag.publish(diagnostic_array(
            time_msg(self.sim_ns), f'{self.get_fully_qualified_name()}: robot', level, text,
            values, hardware_id=self.spec.name))

    # ------------------------------------------------------------------ callbacks
    def _on_command(self, msg: JointState) -> None:
        try:
            targets = targets_from_msg(msg, self.joint_names)
        except ValueError as exc:
            self.dropped_commands += 1
            self.get_logger().warning(f'dropped /joint_commands: {exc}',
                                      throttle_duration_sec=1.0)
            return
        # keep the targets inside the joint range (the actuators' ctrlrange)
        self.targets = np.clip(targets, self.q_lower, self.q_upper)
        if self.mode != 'lockstep' or self.paused:
            return
        stamp = time_to_ns(msg.header.stamp)
        if stamp == 0 or stamp >= self.sim_ns:
            self._step()

    def _on_realtime_tick(self) -> None:
        if not self.paused:
            self._step()

    def _on_heartbeat(self) -> None:
        if (not self.paused and self._last_msgs is not None
                and time.monotonic() - self._last_publish >= self._heartbeat):
            self._send(self._last_msgs)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response):
        self._reset()
        response.success = True
        response.message = f'reset at sim time {self.sim_ns / NS_PER_S:.3f} s'
        return response

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response):
        was = self.paused
        self.paused = bool(request.data)
        response.success = True
        response.message = 'paused' if self.paused else 'running'
        if was and not self.paused and self._last_msgs is not None:
            self._send(self._last_msgs)       # restart the lockstep loop at once
        self._publish_diagnostics()
        return response

    # ------------------------------------------------------------------ viewer
    def _open_viewer(self):
        if not (os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY')):
            self.get_logger().warning('viewer requested but no display (DISPLAY / '
                                      'WAYLAND_DISPLAY unset): running without it')
            return None
        try:
            import mujoco.viewer
            return mujoco.viewer.launch_passive(self.probe.model, self.probe.data)
        except Exception as exc:  # no OpenGL, or a platform that needs mjpython
            self.get_logger().warning(f'cannot open the MuJoCo viewer: {exc}')
            return None

    def destroy_node(self) -> None:
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None
        close = getattr(self.fleet, 'close', None)
        if close is not None:
            close()
        super().destroy_node()


def spin_node(node: Node) -> None:
    """Spin `node` with a single-threaded executor until shutdown (SIGINT / SIGTERM).

    (rclpy.experimental.EventsExecutor was tried: in this Jazzy rclpy its spin() does not run
    timers, and a spin_once loop starved the subscriptions in lockstep.)
    """
    rclpy.spin(node)


def run_node(factory, args=None) -> None:
    """init → build the node → spin until Ctrl-C / SIGTERM → destroy → shutdown (Jazzy form).

    Shared by the console scripts of sim_bridge_node and policy_node."""
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        spin_node(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:        # rclpy.RCLError
        if rclpy.ok():          # a real error, not a publish cut short by Ctrl-C / SIGTERM
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def main(args=None) -> None:
    """Console script `sim_bridge_node`."""
    run_node(SimBridgeNode, args)


if __name__ == '__main__':
    main()
