"""train_node: the SDAC learner behind ROS 2 topics.

Two collectors (parameter `collector`):

* `local` (default): `Trainer.iterate()` runs the in-process fleet (no DDS per step); after
  every episode round the node publishes the new weights, /diagnostics and a progress line,
  and spins once so it stays responsive.
* `topic`: transitions arrive on /sdac/transitions (std_msgs/Float32MultiArray, layout in
  `sdac_ros.nodes.messages`) from any number of policy_node actors (collect mode), on this
  machine or others. Every message → `messages.unpack_transitions` → `Trainer.ingest`; a
  message with a wrong layout (or one the learner refuses) is counted and dropped with a
  throttled warning, never a crash. A timer calls `Trainer.maybe_update()`.

After every update the weights go out on /sdac/policy_weights (UInt8MultiArray of safetensors
bytes, transient local: a late policy_node gets the latest) with version = update count.
/diagnostics carries the cost rates against their limits (WARN when over), training stats and
the dropped-message count. Checkpoints are atomic (`Trainer.save_checkpoint`); with
`resume: true` a restarted node continues from run_dir/checkpoint.safetensors. The CSV log
(run_dir/progress.csv) and the optional TensorBoard scalars are the trainer's.

Stopping: SIGINT once = graceful (local: at the end of the episode round, which is
checkpointed; topic: checkpoint now), SIGINT twice or SIGTERM = stop at once (the last
checkpoint is kept). Parameters: config/train_node.yaml.
"""
from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ['NODE_PARAMETERS', 'TRAIN_PARAMETERS', 'parameter_defaults', 'train_config_from_params',
           'parse_mapping', 'TransitionWindow', 'topic_progress_row', 'diagnostics_statuses',
           'format_duration', 'TrainNode', 'main']

# Parameters that map onto TrainConfig fields: name → (description, (lo, hi) | choices | None).
# Defaults are TrainConfig's own (see `parameter_defaults`), so the two never drift apart.
TRAIN_PARAMETERS: dict[str, tuple[str, Any]] = {
    'robot': ('robot name (config/robots/<robot>.yaml) or a path to a robot YAML file', None),
    'preset': ('SDAC hyperparameter preset', ('fast', 'paper')),
    'sdac': ('SDACConfig overrides on top of the preset, a YAML/JSON mapping, e.g. '
             '"{batch_size: 2000, update_every: 500}"', None),
    'task': ('TaskConfig overrides, a YAML/JSON mapping, e.g. "{gait_frequency: 10.0}"', None),
    'num_envs': ('local: robots simulated in lockstep in-process', (1, 65536)),
    'num_threads': ('native threads for MuJoCo stepping and torch', (1, 1024)),
    'total_steps': ('environment steps (all robots / actors) to train for', (0, 2**62)),
    'run_dir': ("folder of checkpoint.safetensors, progress.csv, eval.csv; '' = "
                'runs/<robot>', None),
    'seed': ('seed of the agent, the episodes and the evaluation', (0, 2**31 - 1)),
    'device': ("torch device: 'auto' (CUDA when present), 'cpu', 'cuda' or 'cuda:<i>'", None),
    'eval_every': ('local: environment steps between evaluations (0 = never)', (0, 2**62)),
    'eval_episodes': ('local: episodes per evaluation', (1, 100000)),
    'keep_candidates': ('local: keep the policies of this many best safe evaluations in '
                        'run_dir/candidates (0 = none)', (0, 1000)),
    'keep_best_checkpoint': ('local: write run_dir/best_checkpoint.safetensors (the full '
                             'checkpoint) whenever best_policy is replaced', None),
    'confirm_seeds': ('local: held-out evaluation seeds a new best policy must also pass '
                      'within every limit without a fall (integer array)', None),
    'checkpoint_every': ('local: episode rounds between checkpoints; topic: updates between '
                         'checkpoints', (1, 1000000)),
    'resume': ('continue from run_dir/checkpoint.safetensors when it exists', None),
    'init_from': ("warm start a new run_dir from another run's checkpoint (or run folder) "
                  "with this run's SDAC settings; '' = from scratch", None),
    'init_policy': ("warm start a new run_dir's actor and normaliser from a policy file "
                    "(critics fresh); '' = off", None),
    'critic_warmup_updates': ('the first this many updates train the critics only',
                              (0, 2**31 - 1)),
    'log_std_max_schedule': ("the actor's log-std cap from an env step on, a YAML/JSON mapping "
                             '"{400000: -4.0, 480000: -4.5}" (\'{}\' = the cap stays sdac\'s '
                             'log_std_max)', None),
    'explorers': ('local: the fleet\'s last this many robots act with a wider noise '
                  'σ·e^explorer_log_std_offset (data collection only; 0 = off)',
                  (0, 4096)),
    'explorer_log_std_offset': ('local: Δ ≥ 0 added to the explorers\' log σ', (0.0, 10.0)),
    'explorer_push': ("local: η ≥ 0: the explorers' mean moves by η along the reward critics' "
                      'ascent (0 = off)', (0.0, 10.0)),
    'explorer_states': ("local: keep: the explorers' states enter the policy step too; drop: "
                        "the policy step uses the policy's own robots' states only",
                        ('keep', 'drop')),
    'step_check_robots': ('a MuJoCo rollout on this many robots tests each policy step: no '
                          'step if it lets more robots fall than the old policy (0 = off)',
                          (0, 4096)),
    'step_check_steps': ('control steps of each step-check rollout', (1, 100000)),
    'step_check_noise': ("step-check action noise as a multiple of the policy's σ (0 = "
                         'deterministic)', (0.0, 10.0)),
    'rollback_unsafe': ('local: an evaluation that falls or breaks a limit on the evaluation or a '
                        'confirm seed puts the last safe actor back (false = off)', None),
    'rollback_margin': ('local: m/s; a safe actor scoring more than this above the best kept '
                        'one rolls back too (< 0 = off: only unsafe ones)', (-1.0, 100.0)),
    'rollback_backtrack': ('local: before a rollback, try this many points 1/2, 1/4, … of the '
                           'way from the last safe actor (0 = off)', (0, 20)),
    'rollback_noise_falls': ('local: a kept actor, run with its own noise on the same seeds, '
                             'may fall in at most this many more episodes than the last safe '
                             'actor (< 0 = off)', (-1, 100000)),
    'collector': ('local: in-process fleet; topic: transitions from /sdac/transitions',
                  ('local', 'topic')),
    'tensorboard': ('also write TensorBoard scalars to run_dir/tb (if torch.utils.tensorboard '
                    'works)', None),
}

#: node-only parameters: name → (default, description, (lo, hi) | choices | None)
NODE_PARAMETERS: dict[str, tuple[Any, str, Any]] = {
    'num_streams': (16, 'topic: most actors (one replay stream each)', (1, 4096)),
    'transitions_topic': ('/sdac/transitions', 'topic: where the actors publish transitions',
                          None),
    'weights_topic': ('/sdac/policy_weights', 'where the weights go after every update', None),
    'queue_depth': (1000, 'topic: history depth of the reliable transitions subscription '
                    '(messages, each one chunk)', (1, 1000000)),
    'update_period': (0.05, 'topic: wall seconds between update checks', (0.001, 60.0)),
    'diagnostics_period': (1.0, 'wall seconds between /diagnostics messages (topic mode; '
                           'local: after every episode round)', (0.05, 3600.0)),
    'progress_period': (10.0, 'topic: wall seconds between progress lines', (0.1, 3600.0)),
    'stats_window': (10000, 'topic: transitions the reward / cost rates are averaged over',
                     (1, 10000000)),
    'exit_when_done': (True, 'shut down after total_steps (else keep publishing diagnostics)',
                       None),
}

_STRING_MAPPINGS = ('sdac', 'task', 'log_std_max_schedule')


def parameter_defaults() -> dict[str, Any]:
    """name → default of every parameter: TrainConfig's defaults for the TRAIN_PARAMETERS
    (mappings as YAML strings) and the node's own for the NODE_PARAMETERS."""
    from sdac_ros.training import TrainConfig

    base = TrainConfig()
    out: dict[str, Any] = {}
    for name in TRAIN_PARAMETERS:
        value = getattr(base, name)
        out[name] = _dump_mapping(value) if name in _STRING_MAPPINGS else value
    out['run_dir'] = ''
    out['init_from'] = ''                       # ROS parameters have no None
    out['init_policy'] = ''
    out['rollback_margin'] = -1.0               # < 0 = None (off)
    out['rollback_noise_falls'] = -1            # < 0 = None (off)
    out.update({name: default for name, (default, _, _) in NODE_PARAMETERS.items()})
    return out


def _dump_mapping(value: Mapping[str, Any]) -> str:
    import json
    return json.dumps(dict(value)) if value else '{}'


def parse_mapping(name: str, text: str) -> dict[str, Any]:
    """A mapping parameter: YAML/JSON ('{batch_size: 64}') or comma-separated key=value pairs
    ('batch_size=64,update_every=50', handy on the command line); values are YAML-parsed.
    '' or '{}' = empty. ValueError naming the parameter on anything else."""
    import yaml

    text = str(text).strip()
    if not text:
        return {}
    if '=' in text and not text.startswith('{'):
        out: dict[str, Any] = {}
        for item in text.split(','):
            key, sep, value = item.partition('=')
            if not sep or not key.strip():
                raise ValueError(f'parameter {name}: expected key=value pairs, got {item!r}')
            out[key.strip()] = yaml.safe_load(value)
        return out
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f'parameter {name}: not YAML/JSON ({exc})') from exc
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ValueError(f'parameter {name} must be a mapping like "{{key: value}}" or '
                         f'"key=value,key=value", got {text!r}')
    return value


def train_config_from_params(values: Mapping[str, Any]):
    """TrainConfig from node parameter values (the TRAIN_PARAMETERS; others are ignored).

    'sdac', 'task' and 'log_std_max_schedule' are YAML/JSON mapping strings. Missing names
    keep TrainConfig defaults.
    ValueError / KeyError (from TrainConfig) name a bad value.
    """
    from sdac_ros.training import TrainConfig

    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    kwargs: dict[str, Any] = {}
    for name in TRAIN_PARAMETERS:
        if name not in values or name not in fields:
            continue
        value = values[name]
        if name in _STRING_MAPPINGS:
            value = parse_mapping(name, value) if isinstance(value, str) else dict(value)
        kwargs[name] = value
    for name in ('init_from', 'init_policy'):   # '' = None
        if name in kwargs:
            kwargs[name] = str(kwargs[name]) or None
    margin = kwargs.get('rollback_margin')
    if isinstance(margin, (int, float)) and not isinstance(margin, bool) and margin < 0:
        kwargs['rollback_margin'] = None         # < 0 = off (ROS parameters have no None)
    falls = kwargs.get('rollback_noise_falls')
    if isinstance(falls, int) and not isinstance(falls, bool) and falls < 0:
        kwargs['rollback_noise_falls'] = None    # < 0 = off
    if not kwargs.get('run_dir'):
        # runs/<robot name>: the file stem when the robot is given as a YAML path
        robot = str(kwargs.get('robot', TrainConfig().robot))
        kwargs['run_dir'] = str(Path('runs') / Path(robot).stem)
    return TrainConfig(**kwargs)


class TransitionWindow:
    """Reward and cost rates of the latest `size` transitions received (topic collector).

    add(arrays) with 'reward' (L,), 'costs' (L, K), 'truncated' (L,); rates() → (reward per
    step, (K,) cost rates), nan before any data.
    """

    def __init__(self, size: int, num_costs: int):
        self.size = int(size)
        self.num_costs = int(num_costs)
        self._chunks: deque = deque()
        self._n = 0
        self.total_steps = 0
        self.episodes = 0

    def add(self, arrays: Mapping[str, np.ndarray]) -> None:
        r = np.asarray(arrays['reward'], dtype=np.float64)
        c = np.asarray(arrays['costs'], dtype=np.float64).reshape(len(r), self.num_costs)
        self._chunks.append((len(r), float(r.sum()), c.sum(axis=0)))
        self._n += len(r)
        self.total_steps += len(r)
        self.episodes += int(np.count_nonzero(arrays.get('truncated', ())))
        while self._chunks and self._n - self._chunks[0][0] >= self.size:
            self._n -= self._chunks.popleft()[0]

    def rates(self) -> tuple[float, np.ndarray]:
        if self._n == 0:
            return math.nan, np.full(self.num_costs, math.nan)
        reward = sum(ch[1] for ch in self._chunks)
        costs = np.sum([ch[2] for ch in self._chunks], axis=0)
        return reward / self._n, costs / self._n


def format_duration(seconds: float) -> str:
    """'1h02m', '3m05s', '12s'; '?' for nan/inf."""
    if seconds is None or not math.isfinite(seconds):
        return '?'
    s = int(round(seconds))
    if s >= 3600:
        return f'{s // 3600}h{(s % 3600) // 60:02d}m'
    if s >= 60:
        return f'{s // 60}m{s % 60:02d}s'
    return f'{s}s'


def topic_progress_row(steps: int, updates: int, total_steps: int, elapsed: float,
                       reward_per_step: float, cost_rates: Sequence[float],
                       cost_names: Sequence[str], cost_limits: Sequence[float]
                       ) -> dict[str, Any]:
    """A progress row of the topic collector with the keys of the local collector's rows
    (so `sdac_ros.training.format_progress` prints both): fall_rate is unknown (nan)."""
    row: dict[str, Any] = {
        'steps': int(steps), 'updates': int(updates), 'time': float(elapsed),
        'reward_per_step': float(reward_per_step), 'fall_rate': math.nan,
        'cost_names': list(cost_names), 'cost_limits': [float(v) for v in cost_limits],
        'eval': None,
    }
    for name, rate in zip(cost_names, cost_rates):
        row[f'cost_{name}'] = float(rate)
    # time left at the rate so far (steps per wall second)
    row['time_left'] = (elapsed / steps * max(total_steps - steps, 0)) if steps else math.nan
    return row


def diagnostics_statuses(row: Mapping[str, Any], counters: Mapping[str, Any],
                         update_stats: Mapping[str, Any] | None = None,
                         node_name: str = '/train_node'
                         ) -> list[tuple[str, str, str, dict[str, Any]]]:
    """The /diagnostics statuses of the learner as (name, level, message, values).

    row: a progress row (steps, updates, reward_per_step, cost_<name>, cost_names,
    cost_limits, fall_rate, time, time_left); counters: node counts (dropped_messages,
    dropped_recent, ingested_messages, actors, weights_version, collector, total_steps, done).
    Status 1 'cost rates': WARN when a rate is over its limit, else OK (no data yet: OK).
    Status 2 'training': WARN while recent messages were dropped, else OK.
    """
    names = list(row.get('cost_names', []))
    limits = list(row.get('cost_limits', []))
    values: dict[str, Any] = {}
    over = []
    for name, lim in zip(names, limits):
        rate = float(row.get(f'cost_{name}', math.nan))
        values[f'{name}_rate'] = rate
        values[f'{name}_limit'] = float(lim)
        if rate > lim:
            over.append(f'{name} {rate:.3g} > {lim:.3g}')
    if over:
        cost_status = ('warn', 'over the limit: ' + ', '.join(over))
    elif all(math.isnan(float(row.get(f'cost_{n}', math.nan))) for n in names):
        cost_status = ('ok', 'no cost data yet')
    else:
        cost_status = ('ok', 'all cost rates within their limits')
    training = {
        'collector': counters.get('collector', ''),
        'steps': int(row.get('steps', 0)), 'total_steps': int(counters.get('total_steps', 0)),
        'updates': int(row.get('updates', 0)),
        'reward_per_step': float(row.get('reward_per_step', math.nan)),
        'fall_rate': float(row.get('fall_rate', math.nan)),
        'time_elapsed_s': float(row.get('time', math.nan)),
        'time_left_s': float(row.get('time_left', math.nan)),
        'weights_version': int(counters.get('weights_version', -1)),
        'ingested_messages': int(counters.get('ingested_messages', 0)),
        'dropped_messages': int(counters.get('dropped_messages', 0)),
        'actors': int(counters.get('actors', 0)),
    }
    for key, value in (update_stats or {}).items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            training[f'update/{key}'] = float(value)
    evaluation = row.get('eval') or {}
    for key in ('mean_return', 'rms_vx', 'fall_rate', 'limits_met'):
        if key in evaluation:
            value = evaluation[key]
            training[f'eval/{key}'] = value if isinstance(value, bool) else float(value)
    dropped = int(counters.get('dropped_messages', 0))
    if counters.get('dropped_recent'):
        train_status = ('warn', f'dropped {dropped} transitions messages with a wrong layout')
    elif counters.get('done'):
        train_status = ('ok', 'training finished')
    else:
        train_status = ('ok', 'training')
    return [(f'{node_name}: cost rates', *cost_status, values),
            (f'{node_name}: training', *train_status, training)]


# ----------------------------------------------------------------------------------- node
def _descriptor(name: str, text: str, spec: Any, default: Any):
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    d = ParameterDescriptor(name=name, description=text, read_only=True)
    if isinstance(spec, tuple) and spec and isinstance(spec[0], str):
        d.additional_constraints = 'one of: ' + ', '.join(spec)
    elif isinstance(spec, tuple) and isinstance(default, bool):
        pass
    elif isinstance(spec, tuple) and isinstance(default, int):
        d.integer_range = [IntegerRange(from_value=int(spec[0]), to_value=int(spec[1]), step=1)]
    elif isinstance(spec, tuple) and isinstance(default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(spec[0]),
                                                     to_value=float(spec[1]), step=0.0)]
    return d


def _make_node_class():
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float32MultiArray, UInt8MultiArray

    from sdac_ros.nodes import messages as msgs

    class TrainNode(Node):
        """SDAC learner: local fleet or transitions topic → updates → weights, diagnostics."""

        def __init__(self, **kwargs):
            super().__init__('train_node', **kwargs)
            from sdac_ros.training import Trainer
            from sdac_ros.task import COST_NAMES

            defaults = parameter_defaults()
            p: dict[str, Any] = {}
            for name, default in defaults.items():
                text, spec = (TRAIN_PARAMETERS[name] if name in TRAIN_PARAMETERS
                              else NODE_PARAMETERS[name][1:])
                p[name] = self.declare_parameter(
                    name, default, _descriptor(name, text, spec, default)).value
                if isinstance(spec, tuple) and spec and isinstance(spec[0], str) \
                        and p[name] not in spec:
                    raise ValueError(f'parameter {name} must be one of {spec}, got {p[name]!r}')
            self.p = p
            self.cfg = train_config_from_params(p)
            self.collector = self.cfg.collector
            t0 = time.monotonic()
            self.trainer = Trainer(self.cfg, num_streams=p['num_streams']) \
                if self.collector == 'topic' else Trainer(self.cfg)
            agent = self.trainer.agent
            self.obs_dim, self.act_dim = int(agent.obs_dim), int(agent.act_dim)
            self.num_costs = int(agent.num_costs)
            self.cost_names = tuple(COST_NAMES[:self.num_costs])
            self.cost_limits = tuple(float(v) for v in self.trainer.sdac_cfg.cost_limits)
            self.counters: dict[str, Any] = {
                'collector': self.collector, 'total_steps': self.cfg.total_steps,
                'dropped_messages': 0, 'dropped_recent': False, 'ingested_messages': 0,
                'actors': 0, 'weights_version': -1, 'done': False}
            self._actors: set[int] = set()
            self._dropped_at_last_diag = 0
            self.last_row: dict[str, Any] = topic_progress_row(
                self.trainer.steps, self.trainer.updates, self.cfg.total_steps, 0.0, math.nan,
                [math.nan] * self.num_costs, self.cost_names, self.cost_limits)
            self.last_update: dict[str, Any] = {}
            self.window = TransitionWindow(p['stats_window'], self.num_costs)
            self.done = False
            self.stop_requested = False
            self._start_wall = time.monotonic()
            self._start_steps = self.trainer.steps
            self._updates_since_ckpt = 0

            self.pub_weights = self.create_publisher(UInt8MultiArray, p['weights_topic'],
                                                     msgs.WEIGHTS_QOS)
            self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            if self.collector == 'topic':
                qos = QoSProfile(depth=p['queue_depth'], history=HistoryPolicy.KEEP_LAST,
                                 reliability=ReliabilityPolicy.RELIABLE)
                self.create_subscription(Float32MultiArray, p['transitions_topic'],
                                         self._on_transitions, qos)
                self.create_timer(p['update_period'], self._on_update_timer, clock=steady)
                self.create_timer(p['diagnostics_period'], self.publish_diagnostics,
                                  clock=steady)
                self.create_timer(p['progress_period'], self._print_progress, clock=steady)
            self.get_logger().info(
                f'{self.cfg.robot}: collector {self.collector}, preset {self.cfg.preset}, '
                f'obs {self.obs_dim}, act {self.act_dim}, run_dir {self.cfg.run_dir}, '
                f'{self.cfg.total_steps:,d} steps '
                + (f'(resumed at {self.trainer.steps:,d} steps, {self.trainer.updates} updates)'
                   if self.trainer.steps else '(new run)')
                + f', ready in {time.monotonic() - t0:.1f} s')
            self.publish_weights()       # late-joining actors start from the learner's policy

        # ----------------------------------------------------------------- publishing
        def publish_weights(self) -> None:
            version = int(self.trainer.updates)
            self.pub_weights.publish(msgs.pack_weights(self.trainer.policy_bytes(), version))
            self.counters['weights_version'] = version

        def publish_diagnostics(self) -> None:
            self.counters['actors'] = len(self._actors)
            dropped = self.counters['dropped_messages']
            self.counters['dropped_recent'] = dropped > self._dropped_at_last_diag
            self._dropped_at_last_diag = dropped
            if self.collector == 'topic':
                self._refresh_topic_row()
            arr = DiagnosticArray()
            arr.header.stamp = self.get_clock().now().to_msg()
            arr.status = [msgs.diagnostic_status(name, level, text, values,
                                                 hardware_id=self.trainer.spec.name)
                          for name, level, text, values in diagnostics_statuses(
                              self.last_row, self.counters, self.last_update,
                              self.get_fully_qualified_name())]
            self.pub_diag.publish(arr)

        def _refresh_topic_row(self) -> None:
            reward, rates = self.window.rates()
            elapsed = time.monotonic() - self._start_wall
            new_steps = self.trainer.steps - self._start_steps
            row = topic_progress_row(self.trainer.steps, self.trainer.updates,
                                     self.cfg.total_steps, elapsed, reward, rates,
                                     self.cost_names, self.cost_limits)
            # time left from this session's rate
            row['time_left'] = (elapsed / new_steps * max(self.cfg.total_steps
                                                          - self.trainer.steps, 0)
                                if new_steps > 0 else math.nan)
            self.last_row = row

        def _print_progress(self) -> None:
            from sdac_ros.training import format_progress

            self._refresh_topic_row()
            self.get_logger().info(format_progress(self.last_row)
                                   + f'  actors {len(self._actors)}'
                                   + f"  dropped {self.counters['dropped_messages']}")

        # ----------------------------------------------------------------- topic collector
        def _on_transitions(self, msg) -> None:
            try:
                actor, arrays = msgs.unpack_transitions(msg, self.obs_dim, self.act_dim,
                                                        self.num_costs)
                self.trainer.ingest(actor, arrays)
            except (ValueError, KeyError, IndexError) as exc:
                self.counters['dropped_messages'] += 1
                self.get_logger().warning(
                    f"dropped a transitions message ({self.counters['dropped_messages']} so "
                    f'far): {exc}', throttle_duration_sec=5.0)
                return
            self.counters['ingested_messages'] += 1
            self._actors.add(actor)
            self.window.add(arrays)

        def _on_update_timer(self) -> None:
            if self.done:
                return
            stats = self.trainer.maybe_update()
            if stats is not None:
                self.last_update = stats
                self.publish_weights()
                self._updates_since_ckpt += 1
                if self._updates_since_ckpt >= self.cfg.checkpoint_every:
                    self.save_checkpoint()
            if self.trainer.steps >= self.cfg.total_steps:
                self.finish()

        def save_checkpoint(self) -> None:
            path = self.trainer.save_checkpoint()
            self._updates_since_ckpt = 0
            self.get_logger().debug(f'checkpoint {path}')

        def finish(self) -> None:
            """total_steps reached (topic collector): checkpoint, final diagnostics."""
            if self.done:
                return
            self.done = True
            self.counters['done'] = True
            self.save_checkpoint()
            self._print_progress()
            self.publish_diagnostics()
            self.get_logger().info(f'done: {self.trainer.steps:,d} steps, '
                                   f'{self.trainer.updates} updates, checkpoint in '
                                   f'{self.cfg.run_dir}')

        # ----------------------------------------------------------------- local collector
        def run_local(self, spin) -> None:
            """Trainer.iterate(): after every episode round publish and spin once."""
            from sdac_ros.training import format_progress

            last_version = self.trainer.updates
            for row in self.trainer.iterate():
                self.last_row = row
                if self.trainer.updates != last_version:
                    last_version = self.trainer.updates
                    self.publish_weights()
                self.get_logger().info(format_progress(row))
                self.publish_diagnostics()
                spin()
                if self.stop_requested:
                    self.get_logger().info('stopped at the end of an episode round '
                                           '(checkpointed); rerun with resume:=true to go on')
                    return
            self.done = True
            self.counters['done'] = True
            self.publish_diagnostics()
            self.get_logger().info(f'done: {self.trainer.steps:,d} steps, '
                                   f'{self.trainer.updates} updates, checkpoint in '
                                   f'{self.cfg.run_dir}')

        def close(self) -> None:
            self.trainer.close()

    return TrainNode


def __getattr__(name: str):
    # TrainNode is built lazily so that the pure functions import without a ROS graph
    if name == 'TrainNode':
        return _node_class()
    raise AttributeError(name)


_NODE_CLASS: list = []


def _node_class():
    if not _NODE_CLASS:
        _NODE_CLASS.append(_make_node_class())
    return _NODE_CLASS[0]


def main(args: list[str] | None = None) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    state = {'interrupts': 0}

    def on_sigint(signum, frame):
        state['interrupts'] += 1
        if node is not None and state['interrupts'] == 1:
            node.stop_requested = True
            print('train_node: stopping (Ctrl-C again to stop at once; the last checkpoint '
                  'is kept)', file=sys.stderr, flush=True)
            return
        raise KeyboardInterrupt

    def on_sigterm(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_sigint)
    signal.signal(signal.SIGTERM, on_sigterm)
    code = 0
    try:
        node = _node_class()()
        if node.collector == 'local':
            node.run_local(lambda: rclpy.spin_once(node, timeout_sec=0.0))
        else:
            while rclpy.ok() and not node.stop_requested:
                rclpy.spin_once(node, timeout_sec=0.05)
                if node.done and node.p['exit_when_done']:
                    break
            if node.stop_requested and not node.done:
                node.save_checkpoint()
                node.get_logger().info(f'stopped: checkpoint at {node.trainer.steps:,d} steps')
    except KeyboardInterrupt:
        print('train_node: interrupted; the last checkpoint is kept (resume:=true goes on)',
              file=sys.stderr, flush=True)
        code = 130
    except (ValueError, KeyError, FileNotFoundError) as exc:
        print(f'train_node: {exc}', file=sys.stderr, flush=True)
        code = 2
    finally:
        if node is not None:
            try:
                node.close()
            finally:
                node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
