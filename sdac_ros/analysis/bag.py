"""rosbag2 (MCAP) input/output with `rosbags`, no rclpy: the writer record_node uses and the
reader analyze uses.

A bag written here is what `ros2 bag record -s mcap` writes: a directory with
`metadata.yaml` (rosbag2 version 9, Jazzy) and `<name>.mcap`, one channel per topic carrying
CDR bytes, the full ros2msg message definition as the schema, and the RIHS01 type hash of
every topic (what `ros2 bag info` and playback check).
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

__all__ = [
    'BAG_VERSION', 'TopicInfo', 'BagWriter', 'message_definition', 'qos_from_profile',
    'read_topics', 'bag_topics', 'iter_messages', 'normalise_msgtype',
]

#: rosbag2 metadata version written by ROS 2 Jazzy
BAG_VERSION = 9
NS_PER_S = 1_000_000_000


def normalise_msgtype(msgtype: str) -> str:
    """'sensor_msgs/msg/JointState' from 'sensor_msgs/JointState' or the full form."""
    parts = msgtype.strip().split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f'bad message type {msgtype!r}; expected pkg/msg/Name')
    return '/'.join(parts)


def _share_dirs() -> list[Path]:
    """Where interface packages install their .msg files: every ament prefix + sys.prefix."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(p) / 'share' for p in prefixes]


def _find_msg_file(msgtype: str) -> Path:
    pkg, kind, name = msgtype.split('/')
    for share in _share_dirs():
        path = share / pkg / kind / f'{name}.msg'
        if path.is_file():
            return path
    raise KeyError(f'no message definition for {msgtype}: not a ROS 2 Jazzy standard type and '
                   f'no {pkg}/{kind}/{name}.msg under {[str(s) for s in _share_dirs()]}')


@lru_cache(maxsize=1)
def _typestore():
    return get_typestore(Stores.ROS2_JAZZY)


@lru_cache(maxsize=None)
def message_definition(msgtype: str) -> tuple[str, str]:
    """(msgdef, rihs01) of a message type, as rosbag2 stores them.

    msgdef: the ros2msg text with every nested definition appended (the MCAP schema);
    rihs01: 'RIHS01_<sha256>' type description hash. Standard Jazzy types come from the
    rosbags typestore; other types are read from <prefix>/share/<pkg>/msg/<Name>.msg of the
    ament prefixes (dependencies included). Unknown types raise KeyError naming the type.
    """
    msgtype = normalise_msgtype(msgtype)
    store = _typestore()
    if msgtype not in store.fielddefs:
        # a private copy, so the shared Jazzy store stays untouched
        store = get_typestore(Stores.ROS2_JAZZY)
        pending = [msgtype]
        while pending:
            name = pending.pop()
            if name in store.fielddefs:
                continue
            types = get_types_from_msg(_find_msg_file(name).read_text(), name)
            store.register(types)
            for _, fields in types.values():
                for _, desc in fields:
                    pending.extend(_nested_types(desc))
    msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    return msgdef, store.hash_rihs01(msgtype)


def _nested_types(desc: Any) -> list[str]:
    """Message types named inside a rosbags field description (nested, arrays, sequences)."""
    found = []
    if isinstance(desc, tuple):
        for item in desc:
            if isinstance(item, str) and item.count('/') == 2:
                found.append(item)
            elif isinstance(item, tuple):
                found.extend(_nested_types(item))
    return found


def _qos_time(ns: int) -> QosTime:
    return QosTime(sec=int(ns) // NS_PER_S, nsec=int(ns) % NS_PER_S)


def qos_from_profile(history: int, depth: int, reliability: int, durability: int,
                     deadline_ns: int, lifespan_ns: int, liveliness: int,
                     liveliness_lease_ns: int) -> Qos:
    """A rosbags `Qos` from the numeric fields of an rclpy QoSProfile (the rmw enums share
    their values with rosbags'). Durations in nanoseconds; 'infinite' is 2^63 − 1 ns."""
    return Qos(history=QosHistory(int(history)), depth=int(depth),
               reliability=QosReliability(int(reliability)),
               durability=QosDurability(int(durability)),
               deadline=_qos_time(deadline_ns), lifespan=_qos_time(lifespan_ns),
               liveliness=QosLiveliness(int(liveliness)),
               liveliness_lease_duration=_qos_time(liveliness_lease_ns),
               avoid_ros_namespace_conventions=False)


class BagWriter:
    """Writes CDR-serialised messages to a new rosbag2 MCAP directory.

    `add_topic` once per topic, `write(topic, t_ns, data)` per message, `close()` once:
    close writes the MCAP summary and metadata.yaml (atomically), so the bag is complete
    only after close. Not thread-safe: call from one thread.
    """

    def __init__(self, path: str | Path, version: int = BAG_VERSION):
        path = Path(path)
        if path.exists():
            raise FileExistsError(f'bag {path} exists already; choose a new output folder')
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._writer = Writer(path, version=version, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    @property
    def topics(self) -> dict[str, str]:
        """topic → message type of the topics added so far."""
        return {t: c.msgtype for t, c in self._connections.items()}

    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Qos] = (),
                  type_hash: str | None = None) -> None:
        """Register a topic; type_hash (RIHS01) defaults to the one of the definition."""
        if topic in self._connections:
            raise ValueError(f'topic {topic} was added already')
        msgtype = normalise_msgtype(msgtype)
        msgdef, rihs01 = message_definition(msgtype)
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=type_hash or rihs01,
            offered_qos_profiles=list(offered_qos))
        self.counts[topic] = 0

    def write(self, topic: str, t_ns: int, data: bytes | memoryview) -> None:
        """One message: t_ns is the receive time (ns), data the CDR bytes."""
        conn = self._connections.get(topic)
        if conn is None:
            raise KeyError(f'topic {topic} was not added to bag {self.path}')
        self._writer.write(conn, int(t_ns), data)
        self.counts[topic] += 1

    def close(self) -> None:
        """Finish the MCAP file and write metadata.yaml; safe to call twice."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            writer.close()


# -------------------------------------------------------------------------------- reading
@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    msgtype: str
    count: int


def bag_topics(path: str | Path) -> dict[str, TopicInfo]:
    """topic → (type, message count) of a rosbag2 directory."""
    from rosbags.highlevel import AnyReader

    with AnyReader([_bag_dir(path)], default_typestore=_typestore()) as reader:
        return {name: TopicInfo(info.msgtype or '', info.msgcount)
                for name, info in reader.topics.items()}


def _bag_dir(path: str | Path) -> Path:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f'bag {path} does not exist')
    if not (path / 'metadata.yaml').is_file():
        raise FileNotFoundError(f'{path} is not a rosbag2 directory (no metadata.yaml); a bag '
                                'that was not closed can be repaired with `ros2 bag reindex`')
    return path


def iter_messages(path: str | Path, topics: Iterable[str] | None = None
                  ) -> Iterator[tuple[str, int, Any]]:
    """(topic, receive time ns, deserialised message) in time order."""
    from rosbags.highlevel import AnyReader

    wanted = None if topics is None else set(topics)
    with AnyReader([_bag_dir(path)], default_typestore=_typestore()) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for conn, t_ns, raw in reader.messages(connections=conns):
            yield conn.topic, t_ns, reader.deserialize(raw, conn.msgtype)


def read_topics(path: str | Path, topics: Iterable[str] | None = None
                ) -> dict[str, list[tuple[int, Any]]]:
    """topic → [(receive time ns, message), ...] for the chosen topics (all by default)."""
    out: dict[str, list[tuple[int, Any]]] = {}
    for topic, t_ns, msg in iter_messages(path, topics):
        out.setdefault(topic, []).append((t_ns, msg))
    return out
