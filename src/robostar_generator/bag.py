"""Recording and replaying the graph's topics as rosbag2 files, with `rosbags` (pure Python).

ros2bag is not on PyPI, so the recorder is an rclpy node that subscribes to each topic in
*raw* mode and writes the received CDR bytes unchanged (no re-serialisation) into a
rosbag2 bag (MCAP by default, as Jazzy; sqlite3 optional). The project's own message
definitions are registered in the bag's typestore, and each connection records the QoS it
was offered, so `ros2 bag info/play` from a full ROS install and any rosbags reader open it.
"""

from __future__ import annotations

import importlib
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robostar_generator import topics as T

__all__ = [
    "BagError",
    "BagPlayer",
    "BagRecorder",
    "BagStats",
    "msg_class",
    "project_typestore",
    "read_bag",
]

MSG_DIRS = (
    Path(__file__).resolve().parents[2] / "msgs" / "robostar_msgs" / "msg",  # source tree
)


class BagError(RuntimeError):
    """A bag could not be written or read; the message says which file and why."""


def _installed_msg_dir() -> Path | None:
    try:
        import robostar_msgs
    except ImportError:
        return None
    # <prefix>/lib/python3.11/site-packages/robostar_msgs -> <prefix>/share/robostar_msgs/msg
    prefix = Path(robostar_msgs.__file__).resolve().parents[4]
    d = prefix / "share" / "robostar_msgs" / "msg"
    return d if d.is_dir() else None


def project_typestore() -> Any:
    """A rosbags Jazzy typestore with the robostar_msgs definitions registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = _installed_msg_dir() or next((d for d in MSG_DIRS if d.is_dir()), None)
    if msg_dir is None:
        raise BagError("robostar_msgs .msg files not found (run the setup step)")
    types: dict[str, Any] = {}
    for f in sorted(msg_dir.glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"robostar_msgs/msg/{f.stem}"))
    ts.register(types)
    return ts


def msg_class(msgtype: str) -> type:
    """'pkg/msg/Name' -> the rclpy message class."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _rosbags_qos(topic: T.Topic) -> Any:
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    zero = QosTime(sec=0, nsec=0)
    life = int(topic.lifespan_s * 1e9)
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=topic.depth,
        reliability=QosReliability.RELIABLE if topic.reliable else QosReliability.BEST_EFFORT,
        durability=(
            QosDurability.TRANSIENT_LOCAL if topic.transient_local else QosDurability.VOLATILE
        ),
        deadline=zero,
        lifespan=QosTime(sec=life // 10**9, nsec=life % 10**9),
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=zero,
        avoid_ros_namespace_conventions=False,
    )


@dataclass
class BagStats:
    """Messages written per topic."""

    counts: dict[str, int]

    @property
    def total(self) -> int:
        return sum(self.counts.values())


class BagRecorder:
    """Subscribe to ``topics`` on ``node`` and write every message to a new bag at ``path``.

    Args:
        node: an rclpy Node that the caller spins.
        path: bag directory to create (must not exist).
        topics: topic names from :data:`robostar_generator.topics.TOPICS`.
        storage: "mcap" (default, as Jazzy) or "sqlite3".

    Call :meth:`close` (or use as a context manager) to finish the bag: it writes
    metadata.yaml; a bag that was never closed is not readable.
    """

    def __init__(
        self, node: Any, path: str | Path, topics: Iterable[str], *, storage: str = "mcap"
    ) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise BagError(f"unknown storage {storage!r}; choose one of {sorted(plugins)}")
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"bag path {self.path} already exists")
        names = list(topics)
        unknown = [t for t in names if t not in T.TOPICS]
        if unknown:
            raise BagError(f"unknown topics {unknown}; known: {sorted(T.TOPICS)}")
        self._node = node
        self._lock = threading.Lock()
        self._writer = Writer(self.path, version=9, storage_plugin=plugins[storage])
        self._writer.open()
        ts = project_typestore()
        self._conns = {}
        self.counts = dict.fromkeys(names, 0)
        self._subs = []
        for name in names:
            topic = T.TOPICS[name]
            self._conns[name] = self._writer.add_connection(
                name, topic.msgtype, typestore=ts, offered_qos_profiles=[_rosbags_qos(topic)]
            )
            self._subs.append(
                node.create_subscription(
                    msg_class(topic.msgtype),
                    name,
                    lambda data, name=name: self._write(name, data),
                    T.qos_profile(name),
                    raw=True,
                )
            )
        self._closed = False

    def _write(self, name: str, data: bytes) -> None:
        t_ns = self._node.get_clock().now().nanoseconds
        with self._lock:
            if self._closed:
                return
            self._writer.write(self._conns[name], t_ns, bytes(data))
            self.counts[name] += 1

    def close(self) -> BagStats:
        """Stop recording and finish the bag. Safe to call twice."""
        with self._lock:
            if not self._closed:
                self._closed = True
                for s in self._subs:
                    self._node.destroy_subscription(s)
                self._writer.close()
        return BagStats(dict(self.counts))

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class BagMessage:
    """One message read back from a bag."""

    topic: str
    msgtype: str
    timestamp_ns: int  # receive time [ns]
    rawdata: bytes
    message: Any  # deserialised with the project typestore (rosbags dataclass)


def read_bag(path: str | Path, *, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Yield the messages of a bag in time order, deserialised with the project typestore."""
    from rosbags.rosbag2 import Reader

    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        raise BagError(f"{path} is not a closed rosbag2 bag (no metadata.yaml)")
    ts = project_typestore()
    wanted = set(topics) if topics is not None else None
    with Reader(path) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for conn, t_ns, raw in reader.messages(connections=conns):
            yield BagMessage(
                conn.topic, conn.msgtype, t_ns, bytes(raw), ts.deserialize_cdr(raw, conn.msgtype)
            )


class BagPlayer:
    """Publish a bag's messages back on their topics with their original relative timing.

    Args:
        node: an rclpy Node (not spun by the player: publishing needs no spinning).
        path: the bag directory.
        rate: playback speed factor (2.0 = twice as fast).
        topics: only these topics (default: all in the bag).
    """

    def __init__(
        self, node: Any, path: str | Path, *, rate: float = 1.0, topics: Iterable[str] | None = None
    ) -> None:
        if not rate > 0:
            raise BagError(f"rate must be > 0, got {rate}")
        self._node = node
        self.rate = rate
        self.messages = list(read_bag(path, topics=topics))
        self._pubs: dict[str, Any] = {}
        for m in self.messages:
            if m.topic not in self._pubs:
                qos = T.qos_profile(m.topic) if m.topic in T.TOPICS else 10
                self._pubs[m.topic] = node.create_publisher(msg_class(m.msgtype), m.topic, qos)

    def play(
        self, *, stop: threading.Event | None = None, wait_for_subscribers: float = 2.0
    ) -> int:
        """Publish everything; returns the number of messages published."""
        deadline = time.monotonic() + wait_for_subscribers
        while time.monotonic() < deadline and not all(
            p.get_subscription_count() > 0 for p in self._pubs.values()
        ):
            time.sleep(0.05)
        if not self.messages:
            return 0
        t0_bag = self.messages[0].timestamp_ns
        t0 = time.monotonic()
        n = 0
        for m in self.messages:
            if stop is not None and stop.is_set():
                break
            due = t0 + (m.timestamp_ns - t0_bag) * 1e-9 / self.rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            self._pubs[m.topic].publish(m.rawdata)
            n += 1
        return n
