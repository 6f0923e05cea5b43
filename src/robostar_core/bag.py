"""Recording and replaying the graph's topics as rosbag2 files, with `rosbags` (pure Python).

ros2bag is not on PyPI, so the recorder is an rclpy node that subscribes to each topic in
*raw* mode and writes the received CDR bytes unchanged (no re-serialisation) into a
rosbag2 bag (MCAP by default, as Jazzy; sqlite3 optional). The project's own message
definitions are registered in the bag's typestore, and each connection records the QoS it
was offered, so `ros2 bag info/play` from a full ROS install and any rosbags reader open it.

Recording is split into files of at most one second (``BagRecorder(split_seconds=1.0)``, as
``ros2 bag record --max-bag-duration``) and ``metadata.yaml`` is rewritten after each, so a
killed recorder loses at most the last second; :func:`reindex` rebuilds the metadata of a bag
from its files (as ``ros2 bag reindex``).
"""

from __future__ import annotations

import importlib
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robostar_core import topics as T

__all__ = [
    "BagError",
    "BagPlayer",
    "BagRecorder",
    "BagStats",
    "msg_class",
    "project_typestore",
    "read_bag",
    "reindex",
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


_EXT = {"mcap": ".mcap", "sqlite3": ".db3"}


def _yaml() -> Any:
    from ruamel.yaml import YAML

    y = YAML(typ="safe")
    y.default_flow_style = False
    return y


def _write_metadata(path: Path, info: dict[str, Any]) -> None:
    """Write ``path/metadata.yaml`` atomically (a reader never sees a half-written file)."""
    from io import StringIO

    buf = StringIO()
    _yaml().dump({"rosbag2_bagfile_information": info}, buf)
    tmp = path / ".metadata.yaml.tmp"
    tmp.write_text(buf.getvalue(), "utf8")
    tmp.replace(path / "metadata.yaml")


def _merge_part(total: dict[str, Any] | None, part: dict[str, Any], name: str) -> dict[str, Any]:
    """Fold one closed part's rosbag2 metadata (file renamed to ``name``) into the bag's."""
    part = dict(part)
    part["relative_file_paths"] = [name]
    part["files"] = [dict(f, path=name) for f in part["files"]]
    if total is None or not total["message_count"]:
        return part
    if not part["message_count"]:
        return total
    t0 = min(total["starting_time"]["nanoseconds_since_epoch"],
             part["starting_time"]["nanoseconds_since_epoch"])  # fmt: skip
    end = max(
        total["starting_time"]["nanoseconds_since_epoch"] + total["duration"]["nanoseconds"],
        part["starting_time"]["nanoseconds_since_epoch"] + part["duration"]["nanoseconds"],
    )
    counts = {t["topic_metadata"]["name"]: t for t in total["topics_with_message_count"]}
    for t in part["topics_with_message_count"]:
        key = t["topic_metadata"]["name"]
        if key in counts:
            counts[key] = dict(counts[key], message_count=counts[key]["message_count"]
                               + t["message_count"])  # fmt: skip
        else:
            counts[key] = t
    return dict(
        total,
        relative_file_paths=[*total["relative_file_paths"], name],
        files=[*total["files"], *part["files"]],
        message_count=total["message_count"] + part["message_count"],
        starting_time={"nanoseconds_since_epoch": t0},
        duration={"nanoseconds": end - t0},
        topics_with_message_count=list(counts.values()),
    )


class BagRecorder:
    """Subscribe to ``topics`` on ``node`` and write every message to a new bag at ``path``.

    Args:
        node: an rclpy Node that the caller spins.
        path: bag directory to create (must not exist).
        topics: topic names from :data:`robostar_core.topics.TOPICS`.
        storage: "mcap" (default, as Jazzy) or "sqlite3".
        split_seconds: close the current file and start the next one after this long [s]
            (as ``ros2 bag record --max-bag-duration``); ``None`` writes one file.

    Crash safety: each file is a complete, closed rosbag2 storage file, and ``metadata.yaml``
    is rewritten (atomically) after every file, so a recorder killed with SIGKILL or by a
    power cut loses only the file it was writing: at most ``split_seconds`` of messages. The
    open file lives in a hidden ``.part-N`` folder until it is closed. Call :meth:`close` (or
    use as a context manager) to finish the bag.
    """

    def __init__(
        self,
        node: Any,
        path: str | Path,
        topics: Iterable[str],
        *,
        storage: str = "mcap",
        split_seconds: float | None = 1.0,
    ) -> None:
        from rosbags.rosbag2 import StoragePlugin

        plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise BagError(f"unknown storage {storage!r}; choose one of {sorted(plugins)}")
        if split_seconds is not None and not split_seconds > 0:
            raise BagError(f"split_seconds must be > 0 or None, got {split_seconds}")
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"bag path {self.path} already exists")
        names = list(topics)
        unknown = [t for t in names if t not in T.TOPICS]
        if unknown:
            raise BagError(f"unknown topics {unknown}; known: {sorted(T.TOPICS)}")
        self._node = node
        self._lock = threading.Lock()
        self._plugin = plugins[storage]
        self._ext = _EXT[storage]
        self.split_seconds = split_seconds
        self._typestore = project_typestore()
        self._names = names
        self.path.mkdir(parents=True)
        self._part_index = 0
        self._metadata: dict[str, Any] | None = None
        self._open_part()
        self.counts = dict.fromkeys(names, 0)
        self._subs = []
        for name in names:
            topic = T.TOPICS[name]
            self._subs.append(
                node.create_subscription(
                    msg_class(topic.msgtype),
                    name,
                    lambda data, name=name: self._write(name, data),
                    T.qos_profile(name),
                    raw=True,
                )
            )
        self._timer = (
            node.create_timer(min(0.1, split_seconds / 4), self.maybe_split)
            if split_seconds is not None
            else None
        )
        self._closed = False

    # --- parts --------------------------------------------------------------------------
    @property
    def files(self) -> list[str]:
        """The closed files of the bag, in order (relative to :attr:`path`)."""
        return [] if self._metadata is None else list(self._metadata["relative_file_paths"])

    def _open_part(self) -> None:
        from rosbags.rosbag2 import Writer

        self._part_dir = self.path / f".part-{self._part_index}"
        self._writer = Writer(self._part_dir, version=9, storage_plugin=self._plugin)
        self._writer.open()
        self._conns = {
            name: self._writer.add_connection(
                name,
                T.TOPICS[name].msgtype,
                typestore=self._typestore,
                offered_qos_profiles=[_rosbags_qos(T.TOPICS[name])],
            )
            for name in self._names
        }
        self._part_t0 = time.monotonic()
        self._part_count = 0

    def _close_part(self) -> None:
        import shutil

        self._writer.close()
        info = _yaml().load((self._part_dir / "metadata.yaml").read_text())
        info = info["rosbag2_bagfile_information"]
        name = f"{self.path.name}_{self._part_index}{self._ext}"
        (self._part_dir / info["relative_file_paths"][0]).replace(self.path / name)
        shutil.rmtree(self._part_dir)
        self._metadata = _merge_part(self._metadata, info, name)
        _write_metadata(self.path, self._metadata)
        self._part_index += 1

    def maybe_split(self) -> None:
        """Close the current file and open the next when it is older than ``split_seconds``
        and holds messages (called by a timer of the node, and on every write)."""
        with self._lock:
            self._maybe_split_locked()

    def _maybe_split_locked(self) -> None:
        if self._closed or self.split_seconds is None or not self._part_count:
            return
        if time.monotonic() - self._part_t0 >= self.split_seconds:
            self._close_part()
            self._open_part()

    def _write(self, name: str, data: bytes) -> None:
        t_ns = self._node.get_clock().now().nanoseconds
        with self._lock:
            if self._closed:
                return
            self._maybe_split_locked()
            self._writer.write(self._conns[name], t_ns, bytes(data))
            self._part_count += 1
            self.counts[name] += 1

    def close(self) -> BagStats:
        """Stop recording and finish the bag. Safe to call twice."""
        with self._lock:
            if not self._closed:
                self._closed = True
                if self._timer is not None:
                    self._node.destroy_timer(self._timer)
                for s in self._subs:
                    self._node.destroy_subscription(s)
                if self._part_count or self._metadata is None:
                    self._close_part()
                else:  # an empty last file adds nothing
                    import shutil

                    self._writer.close()
                    shutil.rmtree(self._part_dir)
        return BagStats(dict(self.counts))

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def reindex(path: str | Path) -> dict[str, Any]:
    """Rebuild ``metadata.yaml`` of a bag from its storage files (as ``ros2 bag reindex``).

    Every closed ``*.mcap`` / ``*.db3`` file in ``path`` is read (its own index); a file that
    cannot be read, and the hidden ``.part-N`` folder of a recorder that was killed, are left
    out. Returns the new bag information (``relative_file_paths``, ``message_count``, ...).

    Raises:
        BagError: no readable storage file.
    """
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.rosbag2.metadata import dump_qos_v9
    from rosbags.rosbag2.storage_mcap import McapReader
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader

    path = Path(path)
    readers = {".mcap": (McapReader, "mcap"), ".db3": (Sqlite3Reader, "sqlite3")}

    def order(f: Path) -> tuple[int, str]:
        tail = f.stem.rsplit("_", 1)[-1]
        return (int(tail) if tail.isdigit() else -1, f.name)

    files = sorted((f for f in path.iterdir() if f.suffix in readers), key=order)
    total: dict[str, Any] | None = None
    skipped = []
    for f in files:
        cls, storage = readers[f.suffix]
        reader = cls(f)
        try:
            reader.open()
        except (ReaderError, OSError) as exc:
            skipped.append((f.name, str(exc)))
            continue
        try:
            meta = reader.metadata
            start = meta.start_time if meta.message_count else 0
            part = {
                "version": 9,
                "storage_identifier": storage,
                "relative_file_paths": [f.name],
                "duration": {"nanoseconds": max(0, meta.duration - 1)},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": meta.message_count,
                "topics_with_message_count": [
                    {
                        "topic_metadata": {
                            "name": c.topic,
                            "type": c.msgtype,
                            "serialization_format": c.ext.serialization_format,
                            "offered_qos_profiles": dump_qos_v9(c.ext.offered_qos_profiles),
                            "type_description_hash": c.digest,
                        },
                        "message_count": c.msgcount,
                    }
                    for c in reader.connections
                ],
                "compression_format": "",
                "compression_mode": "",
                "files": [
                    {
                        "path": f.name,
                        "starting_time": {"nanoseconds_since_epoch": start},
                        "duration": {"nanoseconds": max(0, meta.duration - 1)},
                        "message_count": meta.message_count,
                    }
                ],
                "custom_data": None,
                "ros_distro": "rosbags",
            }
        finally:
            reader.close()
        total = _merge_part(total, part, f.name)
    if total is None:
        raise BagError(f"{path}: no readable storage file ({skipped or 'none found'})")
    _write_metadata(path, total)
    return dict(total, skipped=skipped)


@dataclass(frozen=True)
class BagMessage:
    """One message read back from a bag."""

    topic: str
    msgtype: str
    timestamp_ns: int  # receive time [ns]
    rawdata: bytes
    message: Any  # deserialised with the project typestore (rosbags dataclass)


def read_bag(path: str | Path, *, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Yield the messages of a bag in time order, deserialised with the project typestore.

    A bag without ``metadata.yaml`` (its recorder was killed before closing a file) is
    re-indexed first (:func:`reindex`).
    """
    from rosbags.rosbag2 import Reader

    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        if not path.is_dir():
            raise BagError(f"{path} is not a rosbag2 bag")
        reindex(path)  # a recorder that died before its first file closed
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
