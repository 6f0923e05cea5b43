"""Cyclone DDS plumbing for the G1 low-level topics (no ROS: the robot speaks plain DDS).

Topics: `rt/lowstate` (robot -> us), `rt/lowcmd` (full low-level control) and `rt/arm_sdk`
(upper-body overlay). Unitree's own participants live on DDS domain 0 on the robot's wired network;
`network_interface` pins Cyclone DDS to that interface (e.g. "eth0"), or to "lo" for the loopback
fake robot or Unitree's simulator on the same machine.

DDS version: the project runs Cyclone DDS 0.10.2, the version Unitree's stack runs (the PyPI SDK
`unitree_sdk2` 1.0.1 pins ``cyclonedds==0.10.2``; the C++ ``unitree_sdk2`` vendors Cyclone 0.10.2).
Cyclone 11 announces other XTypes type hashes for the same IDL, and a 0.10.2 peer that asks it for
the type definitions can crash. :func:`dds_version` says what runs; :class:`PeerTypeGuard` finds
a peer whose type information differs from ours, so the bridge can refuse to arm against it.

Discovery on a loopback: Cyclone 0.10 disables multicast on an interface without the MULTICAST
flag (Linux's `lo`), so two processes on one machine never meet by multicast. On a loopback
interface this module therefore adds a unicast peer list (127.0.0.1: Cyclone then probes the
well-known ports of participant indices 0-9) and takes a participant index itself
(``ParticipantIndex auto``), so peers find it the same way. No root needed, and a peer without a
peer list (Unitree's SDK on `lo`) is found too: with multicast off, Cyclone 0.10 gives it an index.

QoS: readers are BEST_EFFORT, KEEP_LAST 1 (only the newest state matters, and a best-effort reader
matches any writer); writers are RELIABLE, KEEP_LAST 1 (Cyclone's default reliability, so the
writer matches both best-effort and reliable readers on the robot).
"""

from __future__ import annotations

import importlib.metadata
import os
import threading
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar
from xml.sax.saxutils import quoteattr

from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from robostar_sim.exceptions import BridgeError

__all__ = [
    "TOPIC_ARM_SDK",
    "TOPIC_LOWCMD",
    "TOPIC_LOWSTATE",
    "UNITREE_CYCLONEDDS_VERSION",
    "DdsParticipant",
    "LatestReader",
    "PeerTypeGuard",
    "PeerTypeMismatchError",
    "TypeMismatch",
    "dds_version",
    "is_loopback",
]

TOPIC_LOWSTATE = "rt/lowstate"
TOPIC_LOWCMD = "rt/lowcmd"
TOPIC_ARM_SDK = "rt/arm_sdk"
UNITREE_CYCLONEDDS_VERSION = "0.10.2"  # PyPI unitree_sdk2 1.0.1: Requires-Dist cyclonedds==0.10.2

T = TypeVar("T")


@dataclass
class _DomainEntry:
    domain: Domain
    interface: str | None
    peers: tuple[str, ...]
    users: int = 0


_DOMAINS: dict[int, _DomainEntry] = {}  # configured domains of this process
# Creating topics and endpoints of one domain from two threads at once crashes Cyclone's Python
# binding (0.10.2: a segfault in Topic creation; 11: a DDSException), e.g. a robot thread and the
# bridge starting together: every entity of this module is created and deleted, and _DOMAINS
# changed, under this lock.
_ENTITY_LOCK = threading.RLock()

_READER_QOS = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1))
_WRITER_QOS = Qos(Policy.Reliability.Reliable(max_blocking_time=0), Policy.History.KeepLast(1))


def dds_version() -> str:
    """The Cyclone DDS this process runs: the Python binding's version and its C library.

    E.g. ``"Cyclone DDS 0.10.2 (C library /usr/lib/x86_64-linux-gnu/libddsc.so.0.10.2)"``.
    """
    version = importlib.metadata.version("cyclonedds")
    try:
        from cyclonedds import __library__  # written by the binding's build: the C library used

        library = os.path.realpath(str(__library__.library_path))
    except (ImportError, AttributeError):
        library = "bundled"
    return f"Cyclone DDS {version} (C library {library})"


def is_loopback(network_interface: str | None) -> bool:
    """Whether ``network_interface`` names a loopback interface ("lo" on Linux, "lo0" on macOS)."""
    return bool(network_interface) and network_interface.rstrip("0123456789") == "lo"


def _config_xml(network_interface: str | None, peers: Sequence[str] = ()) -> str | None:
    """Cyclone XML for an interface and unicast discovery peers (loopback: 127.0.0.1 added)."""
    peers = tuple(peers) + (("127.0.0.1",) if is_loopback(network_interface) else ())
    if not network_interface and not peers:
        return None
    general = (
        f"<General><Interfaces><NetworkInterface name={quoteattr(network_interface)}/>"
        "</Interfaces></General>"
        if network_interface
        else ""
    )
    discovery = ""
    if peers:
        listed = "".join(f"<Peer address={quoteattr(p)}/>" for p in dict.fromkeys(peers))
        discovery = (
            "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
            f"<Peers>{listed}</Peers></Discovery>"
        )
    return f"<CycloneDDS><Domain>{general}{discovery}</Domain></CycloneDDS>"


class DdsParticipant:
    """A DDS participant on one domain, optionally pinned to one network interface.

    Args:
        domain_id: DDS domain (the robot uses 0).
        network_interface: Interface name, e.g. "eth0" or "lo"; None lets Cyclone choose.
        peers: Unicast discovery peers (addresses, optionally ``host:port``), for networks
            without multicast; a loopback interface adds 127.0.0.1 by itself.

    The first participant of a domain id in a process configures it; later ones must ask for
    the same interface and peers. :meth:`close` (or ``with``) deletes the participant and
    everything it created; when the last one of a domain closes, the domain is deleted too, so
    the id can be configured again.
    """

    def __init__(
        self,
        domain_id: int = 0,
        *,
        network_interface: str | None = None,
        peers: Sequence[str] = (),
    ) -> None:
        self.domain_id = int(domain_id)
        self._configured = False
        config = _config_xml(network_interface, peers)
        with _ENTITY_LOCK:
            if config:  # one configured Domain per id and process; it must outlive participants
                known = _DOMAINS.get(self.domain_id)
                if known is None:
                    known = _DOMAINS[self.domain_id] = _DomainEntry(
                        Domain(self.domain_id, config), network_interface, tuple(peers)
                    )
                elif (known.interface, known.peers) != (network_interface, tuple(peers)):
                    raise BridgeError(
                        f"DDS domain {self.domain_id} is already bound to interface "
                        f"{known.interface!r} (peers {list(known.peers)}) in this process, not "
                        f"{network_interface!r} (peers {list(peers)})"
                    )
                known.users += 1
                self._configured = True
            try:
                self.participant = DomainParticipant(self.domain_id)
            except Exception:
                self._release_domain()
                raise
        self._topics: dict[str, Topic] = {}
        self._entities: list[object] = []
        self._closed = False

    @property
    def guid(self) -> uuid.UUID:
        """The participant's GUID (as remote endpoints' ``participant_key`` names it)."""
        return self.participant.guid

    def topic(self, name: str, datatype: type) -> Topic:
        """The topic `name` of `datatype` (created once)."""
        self._check_open()
        with _ENTITY_LOCK:
            if name not in self._topics:
                self._topics[name] = Topic(self.participant, name, datatype)
            return self._topics[name]

    def writer(self, name: str, datatype: type) -> DataWriter:
        """A RELIABLE, KEEP_LAST 1 writer on topic `name`."""
        with _ENTITY_LOCK:
            writer = DataWriter(self.participant, self.topic(name, datatype), qos=_WRITER_QOS)
        self._entities.append(writer)
        return writer

    def reader(self, name: str, datatype: type, *, depth: int = 1) -> LatestReader:
        """A BEST_EFFORT, KEEP_LAST ``depth`` reader on topic `name` (1: only the newest sample
        matters, as for the robot state; more for request / response topics)."""
        qos = (
            _READER_QOS
            if depth == 1
            else Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(depth))
        )
        with _ENTITY_LOCK:
            reader = DataReader(self.participant, self.topic(name, datatype), qos=qos)
        self._entities.append(reader)
        return LatestReader(reader, self)

    def close(self) -> None:
        """Delete the participant and its readers, writers and topics (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._entities.clear()
        self._topics.clear()
        participant = self.participant
        del self.participant
        # dds_delete of the participant deletes its children; the Python objects of the children
        # then drop their handles on their own (cyclonedds keeps a registry of live entities)
        with _ENTITY_LOCK:
            participant.__del__()
            self._release_domain()

    def _release_domain(self) -> None:
        if not self._configured:
            return
        self._configured = False
        entry = _DOMAINS.get(self.domain_id)
        if entry is None:
            return
        entry.users -= 1
        if entry.users <= 0:
            del _DOMAINS[self.domain_id]
            entry.domain.__del__()

    def _check_open(self) -> None:
        if self._closed:
            raise BridgeError(f"DDS participant on domain {self.domain_id} is closed")

    def __enter__(self) -> DdsParticipant:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LatestReader(Generic[T]):
    """Non-blocking access to the newest sample of a reader."""

    def __init__(self, reader: DataReader, owner: DdsParticipant | None = None) -> None:
        self.reader = reader
        self._owner = owner  # the participant must outlive its readers

    def take_latest(self) -> T | None:
        """The newest unread sample, or None if nothing arrived since the last call."""
        samples = self.take_all()
        return samples[-1] if samples else None

    def take_all(self) -> list[T]:
        """Every unread sample with data, oldest first (Cyclone also returns data-less
        ``InvalidSample`` markers when a writer goes away; those are dropped)."""
        return [s for s in self.reader.take(N=256) if not isinstance(s, InvalidSample)]


@dataclass(frozen=True)
class TypeMismatch:
    """A remote endpoint on one of our topics whose type information is not ours.

    Attributes:
        topic: Topic name, e.g. "rt/lowstate".
        kind: "writer" or "reader" (the remote endpoint's role).
        participant: GUID of the remote participant.
        type_name: The type name the remote endpoint announces.
        reason: What differs (type name, or the XTypes type identifier).
    """

    topic: str
    kind: str
    participant: uuid.UUID
    type_name: str
    reason: str

    def __str__(self) -> str:
        return f"{self.kind} on {self.topic} of participant {self.participant}: {self.reason}"


class PeerTypeMismatchError(BridgeError):
    """A peer announces other type information for a robot topic than this process uses."""

    def __init__(self, mismatches: Sequence[TypeMismatch]) -> None:
        self.mismatches = tuple(mismatches)
        listed = "; ".join(str(m) for m in self.mismatches)
        super().__init__(
            f"refusing to arm: a DDS peer's type information differs from ours ({listed}). This "
            f"process runs {dds_version()}; Unitree's stack runs Cyclone DDS "
            f"{UNITREE_CYCLONEDDS_VERSION}. Install that version (scripts/setup_env.py does) on "
            "both sides."
        )


def _wire_name(datatype: type) -> str:
    """``unitree_hg.msg.dds_.LowCmd_`` -> ``unitree_hg::msg::dds_::LowCmd_`` (as announced)."""
    return datatype.__idl_typename__.replace(".", "::")


class PeerTypeGuard:
    """Watches discovery for remote endpoints on our topics whose type information differs.

    A remote endpoint matches when it announces the same type name and, if it sends one, the same
    complete XTypes type identifier as the local type (an endpoint that sends no identifier is
    judged by its name only). Non-blocking: :meth:`poll` takes what discovery found since the
    last call.

    Args:
        participant: Our participant.
        topics: Topic name -> the local IDL type on it.
    """

    def __init__(self, participant: DdsParticipant, topics: Mapping[str, type]) -> None:
        self._participant = participant
        self._own = participant.guid
        self._expected = {
            name: (_wire_name(t), t.__idl__.get_type_id()) for name, t in topics.items()
        }
        with _ENTITY_LOCK:
            self._readers = {
                "writer": BuiltinDataReader(participant.participant, BuiltinTopicDcpsPublication),
                "reader": BuiltinDataReader(participant.participant, BuiltinTopicDcpsSubscription),
            }
        self.mismatches: list[TypeMismatch] = []
        self.matched = 0  # remote endpoints on our topics whose types agree

    def poll(self) -> list[TypeMismatch]:
        """Mismatches discovered since the last call (also appended to :attr:`mismatches`)."""
        found: list[TypeMismatch] = []
        for kind, reader in self._readers.items():
            for ep in reader.take(N=64):
                if isinstance(ep, InvalidSample) or ep.participant_key == self._own:
                    continue
                expected = self._expected.get(ep.topic_name)
                if expected is None:
                    continue
                name, type_id = expected
                reason = None
                if ep.type_name != name:
                    reason = f"type {ep.type_name!r}, ours {name!r}"
                elif ep.type_id is not None and ep.type_id != type_id:
                    reason = f"XTypes type identifier of {name} differs from ours"
                if reason is None:
                    self.matched += 1
                    continue
                found.append(TypeMismatch(ep.topic_name, kind, ep.participant_key, name, reason))
        self.mismatches.extend(found)
        return found
