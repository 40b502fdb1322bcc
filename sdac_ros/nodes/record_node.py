"""record_node: records chosen topics to a rosbag2 MCAP directory (what `ros2 bag record -s
mcap` writes; `ros2 bag info/play` and `rosbags` read it).

Topics are subscribed as raw CDR bytes (no deserialisation) once a publisher shows up in
the graph; the subscription QoS adapts to the publishers (reliable / transient-local only
when every publisher offers it, like rosbag2). Each message is written with its receive
time (the node clock: wall time, or sim time with use_sim_time). SIGINT / SIGTERM close
the bag cleanly (MCAP summary + metadata.yaml), as does `max_duration`.

    ros2 run sdac_ros record_node --ros-args --params-file config/record_node.yaml \\
        -p output:=bags/run1
"""
from __future__ import annotations

import importlib
import signal
import sys
import threading
import time
from datetime import datetime
from functools import lru_cache, partial
from pathlib import Path
from typing import Any, Sequence

__all__ = ['DEFAULT_TOPICS', 'PARAMETERS', 'import_message_type', 'adapted_qos',
           'profile_to_rosbags', 'default_output', 'RecordNode', 'main']

#: the topics recorded by default (parameter `topics`)
DEFAULT_TOPICS = ['/joint_states', '/imu/data', '/odom', '/foot_contacts', '/cmd_vel',
                  '/joint_commands', '/diagnostics', '/clock']

#: name → (default, description, (lo, hi) range or None) of every parameter
PARAMETERS: dict[str, tuple[Any, str, tuple[float, float] | None]] = {
    'topics': (DEFAULT_TOPICS, 'Topics to record (absolute names); recording of a topic '
               'starts when its first publisher is discovered', None),
    'output': ('', "Bag directory to create (must not exist); '' = bags/sdac_<date>_<time>",
               None),
    'discovery_period': (0.5, 'How often the graph is searched for not yet recorded '
                         'topics, s', (0.05, 10.0)),
    'max_duration': (0.0, 'Stop and close the bag after this many seconds of wall time '
                     '(0 = until SIGINT/SIGTERM)', (0.0, 1.0e7)),
    'qos_depth': (100, 'History depth of every recording subscription', (1, 100000)),
}


def import_message_type(msgtype: str):
    """The Python message class of 'pkg/msg/Name' (or 'pkg/Name'); ValueError if unknown."""
    parts = msgtype.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        raise ValueError(f'bad message type {msgtype!r}; expected pkg/msg/Name')
    pkg, kind, name = parts
    try:
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f'message type {msgtype} is not importable: {exc}') from exc


def adapted_qos(offered: Sequence[Any], depth: int):
    """Subscription QoS that matches every offered publisher QoS (rosbag2's adaptation):
    reliable only if all publishers are reliable, transient-local only if all are."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliable = bool(offered) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(depth),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                    else DurabilityPolicy.VOLATILE))


def profile_to_rosbags(qos: Any):
    """rosbags `Qos` (bag metadata: offered_qos_profiles) from an rclpy QoSProfile."""
    from sdac_ros.analysis.bag import qos_from_profile

    return qos_from_profile(
        int(qos.history), int(qos.depth), int(qos.reliability), int(qos.durability),
        qos.deadline.nanoseconds, qos.lifespan.nanoseconds, int(qos.liveliness),
        qos.liveliness_lease_duration.nanoseconds)


def default_output(now: datetime | None = None) -> str:
    """bags/sdac_YYYYmmdd_HHMMSS (relative to the working directory)."""
    return str(Path('bags') / (now or datetime.now()).strftime('sdac_%Y%m%d_%H%M%S'))


def _descriptor(name: str):
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    default, text, rng = PARAMETERS[name]
    desc = ParameterDescriptor(name=name, description=text)
    if rng is not None and isinstance(default, int):
        desc.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]),
                                           step=1)]
    elif rng is not None:
        desc.floating_point_range = [FloatingPointRange(from_value=float(rng[0]),
                                                        to_value=float(rng[1]), step=0.0)]
    return desc


@lru_cache(maxsize=1)
def _make_node_class():
    from rclpy.node import Node

    from sdac_ros.analysis.bag import BagWriter

    class RecordNode(Node):
        """Subscribes (raw) to the chosen topics as they appear and writes them to a bag."""

        def __init__(self, **kwargs):
            super().__init__('record_node', **kwargs)
            for name, (default, _, _) in PARAMETERS.items():
                self.declare_parameter(name, default, _descriptor(name))
            p = {name: self.get_parameter(name).value for name in PARAMETERS}
            self.wanted = [str(t) for t in p['topics']]
            bad = [t for t in self.wanted if not t.startswith('/')]
            if bad:
                raise ValueError(f'topics must be absolute names, got {bad}')
            self.depth = int(p['qos_depth'])
            self.max_duration = float(p['max_duration'])
            self.output = Path(p['output'] or default_output())
            self.writer = BagWriter(self.output)
            self._subs: dict[str, Any] = {}
            self._t0 = time.monotonic()
            self.done = False
            self.get_logger().info(f'recording {self.wanted} to {self.output}')
            self.discover()
            self.create_timer(float(p['discovery_period']), self._on_timer)

        def discover(self) -> None:
            """Subscribe to every wanted topic that has a publisher and no subscription yet."""
            types = dict(self.get_topic_names_and_types())
            for topic in self.wanted:
                if topic in self._subs or not types.get(topic):
                    continue
                msgtype = types[topic][0]
                if len(types[topic]) > 1:
                    self.get_logger().warning(
                        f'{topic} has several types {types[topic]}; recording {msgtype}')
                pubs = [i for i in self.get_publishers_info_by_topic(topic)
                        if i.topic_type == msgtype]
                if not pubs:
                    continue          # only subscribers so far: wait for a publisher's QoS
                try:
                    cls = import_message_type(msgtype)
                    offered = [i.qos_profile for i in pubs]
                    type_hash = str(pubs[0].topic_type_hash)
                    if not type_hash.startswith('RIHS01_'):
                        type_hash = None          # no hash offered: the definition's own
                    self.writer.add_topic(topic, msgtype,
                                          [profile_to_rosbags(q) for q in offered], type_hash)
                except (ValueError, KeyError) as exc:
                    self.get_logger().error(f'cannot record {topic}: {exc}')
                    self._subs[topic] = None   # do not retry every period
                    continue
                self._subs[topic] = self.create_subscription(
                    cls, topic, partial(self._on_message, topic),
                    adapted_qos(offered, self.depth), raw=True)
                self.get_logger().info(f'recording {topic} [{msgtype}]')

        def _on_message(self, topic: str, data: bytes) -> None:
            self.writer.write(topic, self.get_clock().now().nanoseconds, data)

        def _on_timer(self) -> None:
            if self.max_duration and time.monotonic() - self._t0 >= self.max_duration:
                self.done = True
                return
            if len(self._subs) < len(self.wanted):      # some topic not found yet
                self.discover()

        def close(self) -> None:
            """Stop recording and finish the bag (idempotent)."""
            for sub in self._subs.values():
                if sub is not None:
                    self.destroy_subscription(sub)
            self._subs = {t: None for t in self._subs}
            self.writer.close()
            total = sum(self.writer.counts.values())
            self.get_logger().info(
                f'wrote {total} messages on {len(self.writer.counts)} topics to {self.output}: '
                + ', '.join(f'{t} {n}' for t, n in self.writer.counts.items()))

    return RecordNode


def __getattr__(name: str):
    # RecordNode is built lazily so that the module's pure functions import without rclpy
    if name == 'RecordNode':
        return _make_node_class()
    raise AttributeError(name)


def main(args: list[str] | None = None) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    # own SIGINT/SIGTERM handlers: finish the bag, then leave (rclpy's would only shut down)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()

    def on_signal(signum, frame):
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = None
    try:
        node = _make_node_class()()
        while not stop.is_set() and not node.done and rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    except (ValueError, FileExistsError) as exc:
        print(f'record_node: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
