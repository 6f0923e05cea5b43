"""Recording and replaying the graph's topics as rosbag2 files, with `rosbags` (pure Python).

ros2bag is not on PyPI, so the recorder is an rclpy node that subscribes to each topic in
*raw* mode and writes the received CDR bytes unchanged (no re-serialisation) into a
rosbag2 bag (MCAP by default, as Jazzy; sqlite3 optional). The project's own message
definitions are registered in the bag's typestore, and each connection records the QoS that
the topic's publishers offered, so `ros2 bag info/play` from a full ROS install and any
rosbags or MCAP reader open it.

Every publisher is heard, as rosbag2's recorder does it: per topic the recorder watches the
publishers that discovery reports (also those that appear later) and subscribes with QoS each
one is compatible with: RELIABLE for reliable publishers, BEST_EFFORT for best-effort ones,
and TRANSIENT_LOCAL besides for transient-local ones, so their retained history is recorded too.
A publisher matched by two of these subscriptions delivers each message twice; the copies are
recognised by the publisher's source timestamp and sequence number, and each message is written
once.

One file per run by default (``max_bag_duration_s`` / ``max_bag_size_bytes`` split it, as
``ros2 bag record --max-bag-duration`` / ``--max-bag-size``). Crash loss is bounded all the
same: every ``flush_seconds`` (0.1 s), and as soon as the stream pauses, the pending messages
are written as a complete MCAP chunk (sqlite3: committed) and the file is synced to disk, so a
recorder killed by SIGKILL or a power cut loses at most that much. :func:`recover` turns the
file such a recorder left behind into a complete bag (every complete chunk; as ``mcap recover``)
and :func:`read_bag` does it by itself; :func:`reindex` rebuilds ``metadata.yaml`` from the files
(as ``ros2 bag reindex``).
"""

from __future__ import annotations

import importlib
import os
import shutil
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robostar_core import topics as T
from robostar_core.errors import RobostarCoreError

__all__ = [
    "BagError",
    "BagPlayer",
    "BagRecorder",
    "BagStats",
    "kinds_for_publishers",
    "msg_class",
    "project_typestore",
    "read_bag",
    "recover",
    "reindex",
]

MSG_DIRS = (
    Path(__file__).resolve().parents[2] / "msgs" / "robostar_msgs" / "msg",  # source tree
)


class BagError(RobostarCoreError, RuntimeError):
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
_PAUSE_S = 0.02  # [s] a stream quiet this long has its pending messages flushed at once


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


def _rosbags_qos_of(profile: Any) -> Any:
    """An rclpy QoSProfile (as discovery reports a publisher's) -> a rosbags Qos."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def t(d: Any) -> Any:
        ns = int(d.nanoseconds) if d is not None else 0
        ns = min(max(ns, 0), 2**63 - 1)
        return QosTime(sec=ns // 10**9, nsec=ns % 10**9)

    return Qos(
        history=(
            QosHistory.KEEP_ALL
            if profile.history == HistoryPolicy.KEEP_ALL
            else QosHistory.KEEP_LAST
        ),
        depth=int(profile.depth),
        reliability=(
            QosReliability.RELIABLE
            if profile.reliability == ReliabilityPolicy.RELIABLE
            else QosReliability.BEST_EFFORT
        ),
        durability=(
            QosDurability.TRANSIENT_LOCAL
            if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
            else QosDurability.VOLATILE
        ),
        deadline=t(profile.deadline),
        lifespan=t(profile.lifespan),
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=t(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=False,
    )


@dataclass(frozen=True)
class _SubKind:
    """The QoS class of one recorder subscription: (reliable, transient_local)."""

    reliable: bool
    transient_local: bool

    def profile(self, depth: int) -> Any:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=max(depth, 100),  # a recorder keeps up with bursts
            reliability=(
                ReliabilityPolicy.RELIABLE if self.reliable else ReliabilityPolicy.BEST_EFFORT
            ),
            durability=(
                DurabilityPolicy.TRANSIENT_LOCAL
                if self.transient_local
                else DurabilityPolicy.VOLATILE
            ),
        )


def kinds_for_publishers(publishers: Iterable[tuple[bool, bool]]) -> set[_SubKind]:
    """The subscriptions that hear every publisher of a topic, as rosbag2 adapts its QoS.

    Args:
        publishers: (reliable, transient_local) of each discovered publisher.

    A VOLATILE subscription of a publisher's reliability hears it live (a reliable subscription
    never matches a best-effort publisher); a transient-local publisher also gets a
    TRANSIENT_LOCAL subscription, which receives what it published before the recorder came.
    """
    kinds = set()
    for reliable, transient_local in publishers:
        kinds.add(_SubKind(reliable, False))
        if transient_local:
            kinds.add(_SubKind(reliable, True))
    return kinds


class BagRecorder:
    """Subscribe to ``topics`` on ``node`` and write every message to a new bag at ``path``.

    Args:
        node: an rclpy Node that the caller spins.
        path: bag directory to create (must not exist).
        topics: topic names from :data:`robostar_core.topics.TOPICS`.
        storage: "mcap" (default, as Jazzy) or "sqlite3".
        max_bag_duration_s: start a new file after this long [s] (as ``ros2 bag record
            --max-bag-duration``); None (default): one file.
        max_bag_size_bytes: start a new file once the current one is this large [bytes] (as
            ``--max-bag-size``); None (default): no limit.
        flush_seconds: write the pending messages as a complete chunk (sqlite3: commit) and
            sync the file at least this often [s], and whenever the stream pauses: the most a
            crash loses.
        discovery_period_s: how often the topics' publishers are looked up [s].

    Subscriptions follow the publishers (module docstring). Closed files are listed in
    ``metadata.yaml`` (rewritten atomically after each); the open file lives in a hidden
    ``.part-N`` folder until it is closed, and :func:`recover` salvages it after a crash. Call
    :meth:`close` (or use as a context manager) to finish the bag.
    """

    def __init__(
        self,
        node: Any,
        path: str | Path,
        topics: Iterable[str],
        *,
        storage: str = "mcap",
        max_bag_duration_s: float | None = None,
        max_bag_size_bytes: int | None = None,
        flush_seconds: float = 0.1,
        discovery_period_s: float = 0.25,
    ) -> None:
        from rosbags.rosbag2 import StoragePlugin

        plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise BagError(f"unknown storage {storage!r}; choose one of {sorted(plugins)}")
        for label, value in (
            ("max_bag_duration_s", max_bag_duration_s),
            ("max_bag_size_bytes", max_bag_size_bytes),
        ):
            if value is not None and not value > 0:
                raise BagError(f"{label} must be > 0 or None, got {value}")
        for label, value in (
            ("flush_seconds", flush_seconds),
            ("discovery_period_s", discovery_period_s),
        ):
            if not value > 0:
                raise BagError(f"{label} must be > 0, got {value}")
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
        self.max_bag_duration_s = max_bag_duration_s
        self.max_bag_size_bytes = max_bag_size_bytes
        self.flush_seconds = float(flush_seconds)
        self._typestore = project_typestore()
        self._names = names
        self.path.mkdir(parents=True)
        self._part_index = 0
        self._metadata: dict[str, Any] | None = None
        self._offered: dict[str, list[Any]] = {name: [] for name in names}
        self._open_part()
        self.counts = dict.fromkeys(names, 0)
        from robostar_core.rosmain import DedupedInput  # the inputs' de-duplication

        # one per topic, shared by its subscriptions: a message is written once
        self._inputs = {
            name: DedupedInput(lambda data, name=name: self._write(name, data), remember=10_000)
            for name in names
        }
        self._subs: dict[str, dict[_SubKind, Any]] = {name: {} for name in names}
        self._closed = False
        for name in names:  # before any publisher is known: reliable, volatile (the default)
            t = T.TOPICS[name]
            self._subscribe(name, _SubKind(t.reliable, False))
        self._discover()
        self._timers = [
            node.create_timer(discovery_period_s, self._discover),
            node.create_timer(min(0.02, self.flush_seconds / 2), self._tick),
        ]

    # --- subscriptions ---------------------------------------------------------------
    def _subscribe(self, name: str, kind: _SubKind) -> None:
        topic = T.TOPICS[name]
        self._subs[name][kind] = self._node.create_subscription(
            msg_class(topic.msgtype),
            name,
            self._inputs[name],
            kind.profile(topic.depth),
            raw=True,
        )

    def _discover(self) -> None:
        """Subscribe as the topics' publishers need (also ones that appeared since)."""
        from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

        own = self._node.get_name()
        for name in self._names:
            infos = [
                i
                for i in self._node.get_publishers_info_by_topic(name)
                if i.node_name != own or i.node_namespace != self._node.get_namespace()
            ]
            offered = [i.qos_profile for i in infos]
            needed = kinds_for_publishers(
                (
                    q.reliability == ReliabilityPolicy.RELIABLE,
                    q.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                )
                for q in offered
            )
            with self._lock:
                if self._closed:
                    return
                if offered:
                    self._offered[name] = offered
                for kind in needed - set(self._subs[name]):
                    self._subscribe(name, kind)

    # --- parts -------------------------------------------------------------------------
    @property
    def files(self) -> list[str]:
        """The closed files of the bag, in order (relative to :attr:`path`)."""
        return [] if self._metadata is None else list(self._metadata["relative_file_paths"])

    def _open_part(self) -> None:
        from rosbags.rosbag2 import Writer

        self._part_dir = self.path / f".part-{self._part_index}"
        self._writer = Writer(self._part_dir, version=9, storage_plugin=self._plugin)
        self._writer.open()
        self._conns: dict[str, Any] = {}  # added at a topic's first message in this file
        self._part_t0 = time.monotonic()
        self._part_count = 0
        self._pending = 0  # messages written since the last flush
        self._t_flush = time.monotonic()
        self._t_last_write = 0.0

    def _connection(self, name: str) -> Any:
        conn = self._conns.get(name)
        if conn is None:
            offered = self._offered[name]
            qos = (
                [_rosbags_qos_of(q) for q in offered] if offered else [_rosbags_qos(T.TOPICS[name])]
            )
            conn = self._conns[name] = self._writer.add_connection(
                name, T.TOPICS[name].msgtype, typestore=self._typestore, offered_qos_profiles=qos
            )
        return conn

    def _flush_locked(self) -> None:
        """The pending messages as a complete chunk (sqlite3: a commit), synced to disk."""
        storage = self._writer.storage
        if storage is None or not self._pending:
            return
        if hasattr(storage, "close_chunk"):  # MCAP
            storage.close_chunk()
            storage.bio.flush()
            os.fsync(storage.bio.fileno())
        else:  # sqlite3
            storage.conn.commit()
        self._pending = 0
        self._t_flush = time.monotonic()

    def _part_size(self) -> int:
        return sum(f.stat().st_size for f in self._part_dir.glob(f"*{self._ext}"))

    def _close_part(self) -> None:
        self._writer.close()
        info = _yaml().load((self._part_dir / "metadata.yaml").read_text())
        info = info["rosbag2_bagfile_information"]
        name = f"{self.path.name}_{self._part_index}{self._ext}"
        (self._part_dir / info["relative_file_paths"][0]).replace(self.path / name)
        shutil.rmtree(self._part_dir)
        self._metadata = _merge_part(self._metadata, info, name)
        _write_metadata(self.path, self._metadata)
        self._part_index += 1

    def _tick(self) -> None:
        """Timer: flush when due or when the stream paused; split when the file is full."""
        with self._lock:
            if self._closed:
                return
            now = time.monotonic()
            if self._pending and (
                now - self._t_flush >= self.flush_seconds or now - self._t_last_write >= _PAUSE_S
            ):
                self._flush_locked()
            self._maybe_split_locked()

    def maybe_split(self) -> None:
        """Close the current file and open the next when it is older than
        ``max_bag_duration_s`` or larger than ``max_bag_size_bytes`` and holds messages."""
        with self._lock:
            self._maybe_split_locked()

    def _maybe_split_locked(self, *, check_size: bool = True) -> None:
        if self._closed or not self._part_count:
            return
        old = (
            self.max_bag_duration_s is not None
            and time.monotonic() - self._part_t0 >= self.max_bag_duration_s
        )
        big = False
        if check_size and self.max_bag_size_bytes is not None:
            self._flush_locked()  # what is on disk is what counts
            big = self._part_size() >= self.max_bag_size_bytes
        if old or big:
            self._close_part()
            self._open_part()

    def _write(self, name: str, data: bytes) -> None:
        t_ns = self._node.get_clock().now().nanoseconds
        with self._lock:
            if self._closed:
                return
            self._maybe_split_locked(check_size=False)  # the size is checked by the timer
            self._writer.write(self._connection(name), t_ns, bytes(data))
            self._part_count += 1
            self._pending += 1
            self._t_last_write = time.monotonic()
            self.counts[name] += 1
            if time.monotonic() - self._t_flush >= self.flush_seconds:
                self._flush_locked()

    def close(self) -> BagStats:
        """Stop recording and finish the bag. Safe to call twice."""
        with self._lock:
            if not self._closed:
                self._closed = True
                for timer in self._timers:
                    self._node.destroy_timer(timer)
                for subs in self._subs.values():
                    for sub in subs.values():
                        self._node.destroy_subscription(sub)
                if self._part_count or self._metadata is None:
                    self._close_part()
                else:  # an empty last file adds nothing
                    self._writer.close()
                    shutil.rmtree(self._part_dir)
        return BagStats(dict(self.counts))

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def recover(path: str | Path) -> dict[str, Any]:
    """Finish a bag whose recorder was killed: salvage the open file, rebuild the metadata.

    The open file of a killed recorder (a hidden ``.part-N`` folder) has no MCAP summary and no
    footer; its records are read in order up to the first incomplete one (the `mcap` library's
    stream reader), and every complete chunk is written again as a complete file
    ``<bag>_<N>.mcap`` beside the closed ones (a sqlite3 file keeps what was committed). Then
    ``metadata.yaml`` is rebuilt (:func:`reindex`). Idempotent; returns reindex's information
    with ``recovered`` (file -> messages salvaged).

    Raises:
        BagError: nothing readable in the bag.
    """
    path = Path(path)
    if not path.is_dir():
        raise BagError(f"{path} is not a rosbag2 bag")
    recovered: dict[str, int] = {}
    for part in sorted(path.glob(".part-*")):
        index = part.name.split("-", 1)[1]
        for f in sorted(part.iterdir()):
            target = path / f"{path.name}_{index}{f.suffix}"
            if f.suffix == ".mcap":
                recovered[target.name] = _salvage_mcap(f, target)
            elif f.suffix == ".db3":
                f.replace(target)
                recovered[target.name] = -1  # what sqlite committed; counted by reindex
        shutil.rmtree(part)
    info = reindex(path)
    return dict(info, recovered=recovered)


def _salvage_mcap(src: Path, dst: Path) -> int:
    """Rewrite the complete records of a truncated MCAP file as a complete file; the count."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import CompressionType, Writer

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    with src.open("rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
        except (McapError, EOFError, ValueError, OSError):
            pass  # the incomplete tail: everything before it is kept
    tmp = dst.with_suffix(".mcap.tmp")
    with tmp.open("wb") as out:
        writer = Writer(out, compression=CompressionType.NONE)
        writer.start(profile="ros2", library="robostar recover")
        schema_ids = {
            sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in schemas.items()
        }
        channel_ids = {
            cid: writer.register_channel(
                c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), c.metadata
            )
            for cid, c in channels.items()
        }
        kept = 0
        for m in messages:
            if m.channel_id in channel_ids:
                writer.add_message(
                    channel_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence
                )
                kept += 1
        writer.finish()
    tmp.replace(dst)
    return kept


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

    A bag whose recorder was killed (an open ``.part-N`` file, or no ``metadata.yaml``) is
    recovered first (:func:`recover`).
    """
    from rosbags.rosbag2 import Reader

    path = Path(path)
    if not path.is_dir():
        raise BagError(f"{path} is not a rosbag2 bag")
    if not (path / "metadata.yaml").is_file() or any(path.glob(".part-*")):
        recover(path)  # a recorder that was killed: salvage its open file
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
