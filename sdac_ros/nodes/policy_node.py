"""policy_node: the SDAC actor behind ROS 2 topics.

Per control step (triggered by a new, complete robot state; see `trigger`):

    state  ← /joint_states, /imu/data, /odom, /foot_contacts     (messages.msgs_to_state)
    t      = stamp − stamp of the episode's first state           (gait clock, ROS/sim time, s)
    obs    = LocomotionController.observation(state, command, t)  (sdac_ros.task, as training)
    a, μ   = Policy.act(obs)                                      (deterministic unless collect)
    q*     = LocomotionController.action_to_target(a, t)          (filter, q_ref, clip)
    /joint_commands ← q*, stamped with the state's stamp          (the lockstep handshake)

Timing: with `trigger: state` (default) the node acts once per new state, i.e. at the rate the
state arrives: sim_bridge_node publishes one state per 20 ms control step of sim time, so the
targets go out at 50 Hz of sim time in lockstep (as fast as the graph runs) and in realtime
mode alike. With `trigger: timer` a ROS-time timer at `control_rate` (50 Hz of sim time under
use_sim_time) acts on the latest complete state (for drivers that publish faster). States are
complete when the four topics carry the same stamp (`sync_slop: 0.0`, sim_bridge stamps all
four with one sim time), stamps within `sync_slop` s, or the latest of each (`sync_slop` < 0).

Commands: /cmd_vel (geometry_msgs/Twist) validated by messages.twist_to_command against the
robot's command ranges (or the *_range parameters): NaN/inf → dropped, past a limit → clamped
(or dropped with `out_of_range: drop`), with a throttled warning; the last good command stays.

Watchdog: when no state has arrived for `watchdog_timeout` s of wall time (steady clock — a
dead simulator also stops sim time), the node enters the damped safe stand: the policy stops,
and the targets ramp linearly from the last targets to the robot's default pose q_ref over
`safe_stand_ramp` s and then stay there, published at 50 Hz wall time. The robot's own PD
(gain kp, damping kd) holds the pose and damps the motion. /diagnostics reports level ERROR
until a state arrives again; then the controller (filter, history, gait clock) restarts.

Collect mode (`collect: true`): the action is sampled from the stochastic policy and
μ(a|s) = its log-probability. When the next state s' arrives, the reward (eq. 20) and the three
costs (tilt, CoM height via Pinocchio, contact timing) are computed from s' with the task code
and the row (s, a, μ, r, c, terminated = 0, truncated, s') is added to a chunk; every
`chunk_length` rows a chunk goes out on /sdac/transitions (messages.pack_transitions). After
`episode_length` steps the row is truncated and the node calls the simulator's reset service
(`reset_service`, std_srvs/Trigger), waits for the response, resets the controller and starts
a new episode on the next state. If the service is not available the episode restarts from the
current state. New weights on /sdac/policy_weights (safetensors bytes) replace the running
policy without a restart when they match its network (same observation / action sizes and
tensor shapes); anything else is refused with an error log and the running policy is kept.
"""
from __future__ import annotations

import math
import time
from collections import deque
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float32MultiArray, UInt8MultiArray
from std_srvs.srv import Trigger

from sdac_ros.nodes import messages as msgs
from sdac_ros.task import CenterOfMass, LocomotionController, TaskConfig, costs, reward
from sim_bridge.node import parameter_descriptor, run_node

__all__ = ['PolicyNode', 'load_policy', 'random_policy', 'sample_with_log_prob', 'main']

TRIGGERS = ('state', 'timer')
RESET_TIMEOUT = 2.0          # wall seconds to wait for the reset service's answer
_STATE_TOPICS = ('joint_states', 'imu', 'odom', 'foot_contacts')


def _descriptor(description: str, lo: float | None = None, hi: float | None = None,
                integer: bool = False, read_only: bool = True,
                choices: tuple[str, ...] = ()) -> ParameterDescriptor:
    """parameter_descriptor with read-only parameters by default."""
    return parameter_descriptor(description, lo, hi, integer, read_only, choices)


def random_policy(obs_dim: int, act_dim: int, seed: int = 0, preset: str = 'fast'):
    """An untrained actor of the right shape (tests, collection from scratch).

    The hidden sizes and log-std settings are those of the SDAC preset `preset`, so that the
    learner's weights (same preset) fit this network; the observation normaliser is off.
    """
    import torch

    from sdac_ros.agent import Policy, SDACConfig
    from sdac_ros.agent.networks import Actor

    cfg = SDACConfig.preset(preset)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        actor = Actor(obs_dim, act_dim, cfg.actor_hidden, cfg.log_std_min, cfg.log_std_max,
                      cfg.init_log_std)
    tensors = {f'actor.{k}': v.detach().clone() for k, v in actor.state_dict().items()}
    tensors['obs_norm.mean'] = torch.zeros(obs_dim)
    tensors['obs_norm.std'] = torch.ones(obs_dim)
    tensors['obs_norm.clip'] = torch.tensor([math.inf])
    tensors['obs_norm.enabled'] = torch.tensor([0])
    tensors['policy.log_std_bounds'] = torch.tensor([cfg.log_std_min, cfg.log_std_max])
    return Policy.from_tensors(tensors)


def sample_with_log_prob(policy, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A stochastic action and its log-probability: (N, A) in [−1, 1] and (N,) log μ(a|s).

    Normalises the observation exactly as `Policy.act` does, then samples the squashed
    Gaussian with `Actor.sample` (which returns log π of the sample).
    """
    import torch

    with torch.no_grad():
        x = torch.from_numpy(np.asarray(obs, dtype=np.float32))
        if policy.normalize_obs:
            x = ((x - policy.obs_mean) / policy.obs_std).clamp(-policy.obs_clip, policy.obs_clip)
        a, logp = policy.actor.sample(x)
    return a.numpy().astype(np.float64), logp.numpy().astype(np.float64)


def load_policy(path: str | Path):
    """A Policy from a checkpoint or an exported policy file (FileNotFoundError if missing)."""
    from sdac_ros.agent import Policy

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'policy file {path} does not exist (train one with '
                                f'sdac-train, or set random_init: true and policy_path: "")')
    return Policy.from_file(path)


class PolicyNode(Node):
    """SDAC actor: observation, action, PD targets; optional transition collection."""

    def __init__(self, **kwargs) -> None:
        super().__init__('policy_node', **kwargs)
        import torch

        from sim_bridge.robot import load_robot

        torch.set_num_threads(1)
        p = self._declare_parameters()
        torch.manual_seed(p['seed'])                 # action sampling (collect mode)
        self.p = p
        self.spec = spec = load_robot(p['robot'])
        self.joint_names = tuple(spec.joint_names)
        self.foot_names = tuple(spec.leg_names)
        self.q_ref = np.asarray(spec.default_q, dtype=np.float64)
        if p['trigger'] not in TRIGGERS:
            raise ValueError(f"trigger must be one of {TRIGGERS}, got {p['trigger']!r}")
        if p['out_of_range'] not in ('clamp', 'drop'):
            raise ValueError(f"out_of_range must be 'clamp' or 'drop', got {p['out_of_range']!r}")
        self.collect = p['collect']
        self.deterministic = p['deterministic'] and not self.collect
        self.ranges = {}
        units = {'vx': 'm/s', 'vy': 'm/s', 'wz': 'rad/s'}
        for key in ('vx', 'vy', 'wz'):
            lo, hi = (float(v) for v in spec.command_ranges[key])
            value = list(self.declare_parameter(f'{key}_range', [lo, hi], _descriptor(
                f'/cmd_vel {key} limits [lo, hi], {units[key]} (default: the robot\'s '
                'training range)')).value)
            if len(value) != 2 or not value[0] <= value[1] or not np.all(np.isfinite(value)):
                raise ValueError(f'{key}_range must be [lo, hi] with lo <= hi, got {value}')
            self.ranges[key] = (float(value[0]), float(value[1]))

        if p['state_qos'] not in ('reliable', 'best_effort'):
            raise ValueError(f"state_qos must be 'reliable' or 'best_effort', "
                             f"got {p['state_qos']!r}")
        self.policy, self.policy_source = self._load(p)
        meta = self._metadata(self.policy)
        # the task settings the policy was trained with: its metadata, then the parameter
        overrides = dict(meta['task']) if isinstance(meta.get('task'), dict) else {}
        overrides.update(_parse_overrides(p['task']))
        self.task_cfg = TaskConfig(**overrides)
        if meta.get('robot') not in (None, '', spec.name):
            raise ValueError(f"policy {self.policy_source} was trained for robot "
                             f"{meta.get('robot')!r}, this node runs {spec.name!r}")
        self.ctrl = LocomotionController(spec, 1, self.task_cfg)
        self._check_policy(self.policy)
        self.com = CenterOfMass(spec) if self.collect else None
        self.phase_offsets = np.asarray(spec.gait_phase_offsets, dtype=np.float64)

        # runtime state
        self._latest: dict[str, object] = {k: None for k in _STATE_TOPICS}
        self._processed_ns: int | None = None       # stamp of the last state acted on
        self._t0_ns: int | None = None              # stamp of the episode's first state
        self._last_state_wall: float | None = None  # steady time of the last joint state
        self._last_targets = self.q_ref.copy()
        self._last_cmd_msg: JointState | None = None
        self.command = np.zeros(3)
        self._last_cmd_time = None
        self.mode = 'waiting'                        # waiting | running | safe_stand
        self._stand_from = self.q_ref.copy()
        self._stand_start = 0.0
        self.compute_ms: deque = deque(maxlen=2000)
        self.counts = dict(steps=0, cmd_vel_clamped=0, cmd_vel_dropped=0, bad_states=0,
                           weights_applied=0, weights_rejected=0, chunks=0, transitions=0,
                           episodes=0, safe_stands=0)
        self.weights_version = -1
        self._pending = None                         # (obs, action, mu_logp, command) of s
        self._chunk: list[dict] = []
        self._awaiting_reset_ns: int | None = None   # stamp when a reset was requested
        self._reset_requested = 0.0                  # steady time of that request
        self._ep_steps = 0

        qos = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                         reliability=(ReliabilityPolicy.RELIABLE if p['state_qos'] == 'reliable'
                                      else ReliabilityPolicy.BEST_EFFORT))
        self.create_subscription(JointState, 'joint_states',
                                 lambda m: self._on_state('joint_states', m), qos)
        self.create_subscription(Imu, 'imu/data', lambda m: self._on_state('imu', m), qos)
        self.create_subscription(Odometry, 'odom', lambda m: self._on_state('odom', m), qos)
        self.create_subscription(JointState, 'foot_contacts',
                                 lambda m: self._on_state('foot_contacts', m), qos)
        self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
        self.pub_cmd = self.create_publisher(JointState, 'joint_commands', msgs.STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(UInt8MultiArray, p['weights_topic'], self._on_weights,
                                 msgs.WEIGHTS_QOS)
        self.pub_tr = None
        self.reset_client = None
        if self.collect:
            self.pub_tr = self.create_publisher(Float32MultiArray, p['transitions_topic'],
                                                msgs.TRANSITIONS_QOS)
            self.reset_client = self.create_client(Trigger, p['reset_service'])
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.02, self._on_watchdog, clock=steady)
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics, clock=steady)
        if p['trigger'] == 'timer':
            self.create_timer(1.0 / p['control_rate'], self._on_control_timer)
        kind = ('collect (stochastic)' if self.collect
                else 'deterministic' if self.deterministic else 'stochastic')
        self.get_logger().info(
            f'{spec.name}: policy {self.policy_source}, obs {self.ctrl.obs_dim}, '
            f'act {spec.n_joints}, {kind}, trigger {p["trigger"]}')

    # ------------------------------------------------------------------ setup
    def _declare_parameters(self) -> dict:
        specs = {
            'robot': ('mini_cheetah', _descriptor(
                'robot name (config/robots/<robot>.yaml) or a path to a robot YAML file')),
            'policy_path': ('', _descriptor(
                "policy file (checkpoint or exported policy); '' = policies/<robot>."
                'safetensors')),
            'random_init': (False, _descriptor(
                "with policy_path '': an untrained actor of the right shape")),
            'random_init_preset': ('fast', _descriptor(
                'SDAC preset whose actor sizes the random init uses (match the learner)',
                choices=('fast', 'paper'))),
            'seed': (0, _descriptor('seed of the random init and the action sampling',
                                    0, 2**31 - 1, integer=True)),
            'deterministic': (True, _descriptor(
                'act with the mean action (ignored in collect mode: always sampled)')),
            'trigger': ('state', _descriptor(
                'state: act on every new complete state; timer: act at control_rate on ROS '
                'time with the latest state', choices=TRIGGERS)),
            'control_rate': (50.0, _descriptor('trigger timer: Hz of ROS time', 1.0, 1000.0)),
            'sync_slop': (0.0, _descriptor(
                'max stamp difference (s) between the four state topics; 0 = identical '
                'stamps; < 0 = use the latest of each', -1.0, 1.0)),
            'state_qos': ('reliable', _descriptor(
                'reliability of the state subscriptions', choices=('reliable', 'best_effort'))),
            'watchdog_timeout': (0.25, _descriptor(
                'wall seconds without /joint_states before the damped safe stand',
                0.02, 60.0)),
            'safe_stand_ramp': (0.5, _descriptor(
                'wall seconds to ramp the targets to the default pose', 0.0, 10.0)),
            'cmd_vel_timeout': (0.0, _descriptor(
                'seconds (ROS time) after the last /cmd_vel before the command falls back to '
                'zero; 0 = keep the last command', 0.0, 3600.0)),
            'out_of_range': ('clamp', _descriptor(
                'a /cmd_vel value past its range: clamp or drop', choices=('clamp', 'drop'))),
            'task': ('{}', _descriptor(
                "TaskConfig overrides the policy was trained with, a YAML mapping, e.g. "
                "'{use_trajectory_generator: true}' (merged over the policy's metadata)")),
            'collect': (False, _descriptor(
                'publish transitions on /sdac/transitions (stochastic actions)')),
            'actor_id': (0, _descriptor('actor id in the transitions layout', 0, 2**31 - 1,
                                        integer=True)),
            'chunk_length': (50, _descriptor('transitions per chunk L', 1, 10000,
                                             integer=True)),
            'episode_length': (500, _descriptor(
                'collect: control steps per episode (then truncated + reset)', 1, 1_000_000,
                integer=True)),
            'reset_service': ('sim_bridge_node/reset', _descriptor(
                'collect: std_srvs/Trigger that resets the robot')),
            'transitions_topic': ('/sdac/transitions', _descriptor('transitions topic')),
            'weights_topic': ('/sdac/policy_weights', _descriptor('policy weights topic')),
            'diagnostics_period': (1.0, _descriptor('wall seconds between /diagnostics',
                                                    0.05, 60.0)),
        }
        return {name: self.declare_parameter(name, default, desc).value
                for name, (default, desc) in specs.items()}

    def _load(self, p: dict):
        if p['random_init']:
            if p['policy_path']:
                raise ValueError('random_init: true needs policy_path: "" (got '
                                 f"{p['policy_path']!r})")
            from sdac_ros.task import observation_dim
            obs_dim = observation_dim(self.spec.n_joints, self.spec.n_legs)
            policy = random_policy(obs_dim, self.spec.n_joints, p['seed'],
                                   p['random_init_preset'])
            return policy, f"random init ({p['random_init_preset']} preset)"
        if p['policy_path']:
            path = Path(p['policy_path']).expanduser()
        else:
            from sim_bridge.paths import policies_dir
            path = policies_dir() / f'{self.spec.name}.safetensors'
        return load_policy(path), str(path)

    @staticmethod
    def _metadata(policy) -> dict:
        # Policy.info: robot and task settings the policy was trained with (may be empty)
        meta = getattr(policy, 'info', None)
        return dict(meta) if isinstance(meta, dict) else {}

    def _check_policy(self, policy) -> None:
        """ValueError unless `policy` maps this robot's observations to its actions."""
        obs_dim, act_dim = int(policy.obs_dim), int(policy.act_dim)
        if (obs_dim, act_dim) != (self.ctrl.obs_dim, self.spec.n_joints):
            raise ValueError(f'policy has obs_dim {obs_dim}, act_dim {act_dim}; the robot '
                             f'{self.spec.name} needs {self.ctrl.obs_dim}, {self.spec.n_joints}')

    # ------------------------------------------------------------------ callbacks: input
    def _on_cmd_vel(self, msg: Twist) -> None:
        check = msgs.twist_to_command(msg, self.ranges, self.p['out_of_range'])
        if check.dropped:                   # one throttle per call site: two call sites
            self.counts['cmd_vel_dropped'] += 1
            self.get_logger().warning(check.reason, throttle_duration_sec=1.0)
        elif check.reason:
            self.counts['cmd_vel_clamped'] += 1
            self.get_logger().warning(check.reason, throttle_duration_sec=1.0)
        if check.command is not None:
            self.command = check.command
            self._last_cmd_time = self.get_clock().now()

    def _on_state(self, topic: str, msg) -> None:
        self._latest[topic] = msg
        if topic == 'joint_states':
            self._last_state_wall = time.monotonic()
            if self.mode == 'safe_stand':
                self._leave_safe_stand()
        if self.p['trigger'] == 'state':
            self._try_step(repeat_ok=(topic == 'joint_states'))

    def _on_control_timer(self) -> None:
        self._try_step(repeat_ok=False)

    def _complete_state(self):
        """(stamp ns, the four messages) when they form one state, else None."""
        latest = self._latest
        if any(latest[k] is None for k in _STATE_TOPICS):
            return None
        stamp = msgs.time_to_ns(latest['joint_states'].header.stamp)
        slop = self.p['sync_slop']
        if slop >= 0.0:
            tol = int(slop * 1e9)
            for k in _STATE_TOPICS[1:]:
                if abs(msgs.time_to_ns(latest[k].header.stamp) - stamp) > tol:
                    return None
        return stamp, tuple(latest[k] for k in _STATE_TOPICS)

    def _try_step(self, repeat_ok: bool) -> None:
        if self.mode == 'safe_stand':
            return
        found = self._complete_state()
        if found is None:
            return
        stamp, four = found
        if self._awaiting_reset_ns is not None:
            return                                   # the episode ended; wait for the reset
        if stamp == self._processed_ns:
            # the same state again (a lockstep heartbeat): answer it again, do not re-act
            if repeat_ok and self._last_cmd_msg is not None:
                self.pub_cmd.publish(self._last_cmd_msg)
            return
        if self._processed_ns is not None and stamp < self._processed_ns:
            return                                   # an old state arriving late
        self._step(stamp, four)

    # ------------------------------------------------------------------ control step
    def _step(self, stamp: int, four) -> None:
        try:
            state = msgs.msgs_to_state(*four, self.joint_names, self.foot_names,
                                       require_effort=self.collect)
        except ValueError as exc:
            self.counts['bad_states'] += 1
            self.get_logger().warning(f'ignored a robot state: {exc}', throttle_duration_sec=1.0)
            return
        self._processed_ns = stamp
        if self.mode != 'running':
            self.mode = 'running'
            self.get_logger().info('robot state received: running the policy')
        self._apply_cmd_timeout()
        tic = time.perf_counter()
        if self._t0_ns is None:
            self._t0_ns = stamp
        t = np.array([(stamp - self._t0_ns) * 1e-9])               # (1,) s, gait clock
        command = self.command[None].copy()                         # (1, 3)
        obs = self.ctrl.observation(state, command, t)              # (1, obs_dim)
        compute = time.perf_counter() - tic
        if self.collect and self._pending is not None:
            if self._finish_transition(state, t, obs):
                return                                               # episode ended: reset
        tic = time.perf_counter()
        action, mu_logp = self._act(obs)
        q_target = self.ctrl.action_to_target(action, t)[0]         # (n,) rad
        compute += time.perf_counter() - tic
        self.compute_ms.append(compute * 1e3)
        self._publish_targets(q_target, four[0].header.stamp)
        self.counts['steps'] += 1
        if self.collect:
            self._pending = (obs[0].copy(), action[0].copy(), float(mu_logp[0]), command[0])

    def _act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(1, A) action in [−1, 1] and (1,) log μ(a|s) (nan when deterministic)."""
        if self.deterministic:
            a = np.asarray(self.policy.act(obs, deterministic=True), dtype=np.float64)
            logp = np.full(1, math.nan)
        else:
            a, logp = sample_with_log_prob(self.policy, obs)
        a = a.reshape(1, -1)
        if not np.all(np.isfinite(a)):
            raise ValueError(f'the policy returned a non-finite action: {a}')
        return a, logp.reshape(1)

    def _publish_targets(self, q_target: np.ndarray, stamp) -> None:
        msg = msgs.targets_to_msg(q_target, self.joint_names, stamp, out=self._last_cmd_msg)
        self._last_targets = np.asarray(q_target, dtype=np.float64).copy()
        self._last_cmd_msg = msg
        self.pub_cmd.publish(msg)

    def _apply_cmd_timeout(self) -> None:
        timeout = self.p['cmd_vel_timeout']
        if timeout <= 0.0 or self._last_cmd_time is None:
            return
        age = (self.get_clock().now() - self._last_cmd_time).nanoseconds * 1e-9
        if age > timeout and np.any(self.command != 0.0):
            self.get_logger().warning(f'no /cmd_vel for {age:.2f} s: command set to zero')
            self.command = np.zeros(3)

    # ------------------------------------------------------------------ collection
    def _finish_transition(self, state, t, next_obs) -> bool:
        """Complete the pending row with s' = state; True when the episode ended here."""
        obs, action, mu_logp, command = self._pending
        self._pending = None
        r = reward(state, command[None], self.task_cfg)                             # (1,)
        com_z = self.com(state)[:, 2]                                               # (1,) m
        c = costs(state, t, com_z, self.phase_offsets, self.spec.tilt_threshold,
                  self.spec.com_height_threshold, self.task_cfg)                    # (1, 3)
        self._ep_steps += 1
        truncated = self._ep_steps >= self.p['episode_length']
        self._chunk.append({'obs': obs, 'action': action, 'mu_logp': mu_logp,
                            'reward': float(r[0]), 'costs': c[0].copy(), 'terminated': False,
                            'truncated': bool(truncated), 'next_obs': next_obs[0].copy()})
        if len(self._chunk) >= self.p['chunk_length']:
            self._flush_chunk()
        if truncated:
            self._end_episode()
            return True
        return False

    def _flush_chunk(self, truncate_last: bool = False) -> None:
        if not self._chunk:
            return
        if truncate_last:
            self._chunk[-1]['truncated'] = True
        arrays = {k: np.array([row[k] for row in self._chunk]) for k in msgs.TRANSITION_FIELDS}
        self.pub_tr.publish(msgs.pack_transitions(self.p['actor_id'], arrays))
        self.counts['chunks'] += 1
        self.counts['transitions'] += len(self._chunk)
        self._chunk = []

    def _end_episode(self) -> None:
        """Reset the simulator (service) and, on its answer, the controller."""
        self.counts['episodes'] += 1
        self._pending = None
        if self.reset_client is not None and self.reset_client.service_is_ready():
            self._awaiting_reset_ns = self._processed_ns
            self._reset_requested = time.monotonic()
            future = self.reset_client.call_async(Trigger.Request())
            future.add_done_callback(self._on_reset_done)
            return
        self.get_logger().warning(f"reset service {self.p['reset_service']} not available: "
                                  'the next episode starts from the current state',
                                  throttle_duration_sec=5.0)
        self._restart_controller()
        self._processed_ns = None     # act on the current state as the first of the episode
        self._try_step(repeat_ok=False)

    def _on_reset_done(self, future) -> None:
        try:
            ok = future.result().success
        except Exception as exc:  # the service died
            ok = False
            self.get_logger().error(f'reset failed: {exc}')
        if not ok:
            self.get_logger().warning('reset refused: the next episode starts from the '
                                      'current state')
        requested = self._awaiting_reset_ns
        self._awaiting_reset_ns = None
        self._restart_controller()
        found = self._complete_state()
        if found is not None and (not ok or found[0] > (requested or 0)):
            if not ok:
                self._processed_ns = None
            self._try_step(repeat_ok=False)

    def _restart_controller(self) -> None:
        self.ctrl.reset()
        self._t0_ns = None
        self._ep_steps = 0
        self._pending = None

    # ------------------------------------------------------------------ weights
    def _on_weights(self, msg: UInt8MultiArray) -> None:
        from sdac_ros.agent import Policy

        try:
            blob, version = msgs.unpack_weights(msg)
            policy = Policy.from_bytes(blob)
            self._check_policy(policy)
            self._check_same_network(policy)
        except Exception as exc:  # any bad payload: refuse, keep the running policy
            self.counts['weights_rejected'] += 1
            self.get_logger().error(f'refused new policy weights ({exc}); keeping the running '
                                    'policy')
            self._publish_diagnostics()
            return
        self.policy = policy
        self.weights_version = version
        self.counts['weights_applied'] += 1
        self.get_logger().info(f'applied policy weights version {version}')
        self._publish_diagnostics()

    def _check_same_network(self, policy) -> None:
        """ValueError when `policy` has another architecture (tensor names or shapes) than
        the running one."""
        new, old = _tensor_shapes(policy), _tensor_shapes(self.policy)
        if new != old:
            diff = sorted(set(new.items()) ^ set(old.items()))[:4]
            raise ValueError(f'network does not match the running policy: {diff}')

    # ------------------------------------------------------------------ watchdog
    def _on_watchdog(self) -> None:
        if (self._awaiting_reset_ns is not None
                and time.monotonic() - self._reset_requested > RESET_TIMEOUT):
            self.get_logger().warning(f'no answer from {self.p["reset_service"]} in '
                                      f'{RESET_TIMEOUT:g} s: the episode restarts from the '
                                      'current state')
            self._awaiting_reset_ns = None
            self._restart_controller()
            self._processed_ns = None
            self._try_step(repeat_ok=False)
        if self._last_state_wall is None:
            return
        missing = time.monotonic() - self._last_state_wall
        if self.mode != 'safe_stand' and missing > self.p['watchdog_timeout']:
            self._enter_safe_stand(missing)
        if self.mode == 'safe_stand':
            ramp = self.p['safe_stand_ramp']
            alpha = 1.0 if ramp <= 0.0 else min(1.0, (time.monotonic() - self._stand_start)
                                                / ramp)
            # linear ramp from the last targets to the default pose q_ref
            q = (1.0 - alpha) * self._stand_from + alpha * self.q_ref
            stamp = (self._latest['joint_states'].header.stamp
                     if self._latest['joint_states'] is not None else msgs.time_msg(0))
            self._publish_targets(q, stamp)

    def _enter_safe_stand(self, missing: float) -> None:
        self.mode = 'safe_stand'
        self.counts['safe_stands'] += 1
        self._stand_from = self._last_targets.copy()
        self._stand_start = time.monotonic()
        self.get_logger().error(f'no /joint_states for {missing:.2f} s: damped safe stand '
                                '(targets → default pose)')
        if self.collect:
            self._flush_chunk(truncate_last=True)
        self._restart_controller()
        self._awaiting_reset_ns = None
        self._publish_diagnostics()

    def _leave_safe_stand(self) -> None:
        self.mode = 'running'
        self.get_logger().info('/joint_states back: leaving the safe stand, running the policy')
        self._restart_controller()
        self._processed_ns = None
        if self.collect:
            self.counts['episodes'] += 1
            if self.reset_client is not None and self.reset_client.service_is_ready():
                self._awaiting_reset_ns = 0
                self._reset_requested = time.monotonic()
                self.reset_client.call_async(Trigger.Request()).add_done_callback(
                    self._on_reset_done)
        self._publish_diagnostics()

    # ------------------------------------------------------------------ diagnostics
    def compute_stats(self) -> tuple[float, float]:
        """(median, p99) of the per-step compute time, ms (nan before the first step)."""
        if not self.compute_ms:
            return math.nan, math.nan
        arr = np.asarray(self.compute_ms)
        return float(np.median(arr)), float(np.percentile(arr, 99))

    def _publish_diagnostics(self) -> None:
        median, p99 = self.compute_stats()
        if self.mode == 'safe_stand':
            missing = time.monotonic() - (self._last_state_wall or time.monotonic())
            level = 'error'
            text = f'safe stand: no /joint_states for {missing:.2f} s'
        elif self.mode == 'waiting':
            level, text = 'warn', 'waiting for the robot state'
        else:
            level, text = 'ok', 'running the policy'
        values = {'mode': self.mode, 'policy': self.policy_source,
                  'weights_version': self.weights_version, 'collect': self.collect,
                  'command': ' '.join(f'{c:.4g}' for c in self.command),
                  'compute_median_ms': median, 'compute_p99_ms': p99, **self.counts}
        self.pub_diag.publish(msgs.diagnostic_array(
            self.get_clock().now().to_msg(), f'{self.get_fully_qualified_name()}: policy',
            level, text, values, hardware_id=self.spec.name))


def _parse_overrides(text: str) -> dict:
    """A YAML mapping of TaskConfig fields; ValueError on anything else."""
    import dataclasses

    import yaml

    value = yaml.safe_load(text) if text.strip() else {}
    if value is None:
        value = {}
    if not isinstance(value, dict):
        raise ValueError(f'task must be a YAML mapping of TaskConfig fields, got {text!r}')
    known = {f.name for f in dataclasses.fields(TaskConfig)}
    unknown = sorted(set(value) - known)
    if unknown:
        raise ValueError(f'task: unknown TaskConfig fields {unknown}; known: {sorted(known)}')
    return {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}


def _tensor_shapes(policy) -> dict:
    """name → shape of the policy's tensors."""
    return {k: tuple(v.shape) for k, v in policy.tensors().items()}


def main(args=None) -> None:
    """Console script `policy_node`."""
    run_node(PolicyNode, args)


if __name__ == '__main__':
    main()
