"""The recorder hears every publisher, whatever QoS it offers, and writes each message once;
one file per run; a SIGKILLed recording is recovered and read by rosbags and by `mcap`."""

from __future__ import annotations

import collections
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from robostar_core.bag import kinds_for_publishers

rclpy = pytest.importorskip("rclpy")

ROOT = Path(__file__).resolve().parents[2]
RECORD = ROOT / "scripts" / "record.py"
SAY = ROOT / "scripts" / "say.py"


def test_subscriptions_follow_the_publishers_qos() -> None:
    kinds = lambda pubs: {(k.reliable, k.transient_local) for k in kinds_for_publishers(pubs)}  # noqa: E731
    assert kinds([]) == set()
    assert kinds([(True, False)]) == {(True, False)}  # default publisher: reliable, volatile
    assert kinds([(False, False)]) == {(False, False)}  # best effort
    # transient local: heard live, and its history through a transient-local subscription
    assert kinds([(True, True)]) == {(True, False), (True, True)}
    assert kinds([(True, False), (False, False), (True, True)]) == {
        (True, False),
        (False, False),
        (True, True),
    }


def _start_recorder(bag: Path, env: dict[str, str], *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(RECORD), "--out", str(bag), *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


def _wait(node, until, timeout: float, what: str) -> None:
    t_end = time.monotonic() + timeout
    while not until():
        assert time.monotonic() < t_end, what
        rclpy.spin_once(node, timeout_sec=0.05)


@pytest.mark.slow
def test_every_kind_of_publisher_is_recorded_exactly_once(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from robostar_msgs.msg import MotionClip
    from std_msgs.msg import String

    from robostar_core import topics as T
    from robostar_core.bag import read_bag

    bag = tmp_path / "bag"
    rclpy.init()
    node = Node("qos_matrix_publishers")
    tl = T.qos_profile(T.TEXT)  # what say.py and the ASR node offer: reliable, transient local
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    expected: dict[str, list[str]] = {T.TEXT: [], T.MOTION: []}
    pubs = []

    def publisher(msg_type, topic: str, qos, tag: str):
        pub = node.create_publisher(msg_type, topic, qos)
        pubs.append(pub)
        return pub

    def send(pub, topic: str, label: str, n: int) -> None:
        for i in range(n):
            text = f"{label}-{i}"
            if topic == T.TEXT:
                pub.publish(String(data=text))
            else:
                pub.publish(MotionClip(utterance_id=text, fps=24.0, dim=133))
            expected[topic].append(text)
            time.sleep(0.01)

    try:
        # published before the recorder exists: only a transient-local subscription gets these
        early = publisher(String, T.TEXT, tl, "early")
        early_motion = publisher(MotionClip, T.MOTION, T.qos_profile(T.MOTION), "early")
        send(early, T.TEXT, "tl-before", 3)
        send(early_motion, T.MOTION, "tl-before", 2)
        rec = _start_recorder(bag, ros_env, "--topics", T.TEXT, T.MOTION)
        default = publisher(String, T.TEXT, 10, "default")  # rclpy's default profile
        default_motion = publisher(MotionClip, T.MOTION, 10, "default")
        be = publisher(String, T.TEXT, best_effort, "be")
        for pub in (early, early_motion, default, default_motion, be):
            _wait(node, lambda pub=pub: pub.get_subscription_count() >= 1, 60, "no recorder")
        time.sleep(0.5)
        send(default, T.TEXT, "default", 20)
        send(default_motion, T.MOTION, "default", 5)
        send(be, T.TEXT, "best-effort", 20)
        send(early, T.TEXT, "tl-live", 5)  # reaches both of its subscriptions: recorded once
        send(early_motion, T.MOTION, "tl-live", 3)
        say = subprocess.run(
            [sys.executable, str(SAY), "said by say.py", "--subscriber-node", ""],
            env=ros_env, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert say.returncode == 0, say.stdout + say.stderr
        expected[T.TEXT].append("said by say.py")
        # a publisher that appears while the recorder runs, with a QoS it had no reason to use
        late = publisher(String, T.TEXT, QoSProfile(depth=5, durability=DurabilityPolicy.VOLATILE,
                                                    reliability=ReliabilityPolicy.BEST_EFFORT),
                         "late")  # fmt: skip
        time.sleep(1.0)
        _wait(node, lambda: late.get_subscription_count() >= 1, 30, "late publisher unheard")
        time.sleep(0.3)
        send(late, T.TEXT, "late", 10)
        time.sleep(1.0)
        rec.send_signal(signal.SIGINT)
        out, _ = rec.communicate(timeout=60)
    finally:
        for pub in pubs:
            node.destroy_publisher(pub)
        node.destroy_node()
        rclpy.try_shutdown()
    assert rec.returncode == 0, out
    got: dict[str, list[str]] = {T.TEXT: [], T.MOTION: []}
    for m in read_bag(bag):
        got[m.topic].append(m.message.data if m.topic == T.TEXT else m.message.utterance_id)
    for topic in (T.TEXT, T.MOTION):
        counts = collections.Counter(got[topic])
        assert sorted(counts) == sorted(expected[topic]), (topic, counts)
        assert set(counts.values()) == {1}, f"{topic}: recorded twice: {counts}"
    assert len(list(bag.glob("*.mcap"))) == 1  # one file per run at the defaults
    # the bag keeps the QoS the publishers offered, as rosbag2 does
    from rosbags.interfaces import QosDurability, QosReliability
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        (text,) = [c for c in reader.connections if c.topic == T.TEXT]
        offered = {(q.reliability, q.durability) for q in text.ext.offered_qos_profiles}
    assert (QosReliability.BEST_EFFORT, QosDurability.VOLATILE) in offered
    assert (QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL) in offered


@pytest.mark.slow
def test_sigkill_keeps_what_a_default_publisher_sent_and_recovery_reads_everywhere(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """500 sentences from a plain rclpy publisher, the recorder killed right after: at least
    95 % are in the recovered bag, read alike by rosbags and by the `mcap` library."""
    from mcap.reader import make_reader
    from rclpy.node import Node
    from std_msgs.msg import String

    from robostar_core import topics as T
    from robostar_core.bag import read_bag

    bag = tmp_path / "bag"
    rec = _start_recorder(bag, ros_env, "--topics", T.TEXT)
    rclpy.init()
    node = Node("kill_test_publisher")
    try:
        pub = node.create_publisher(String, T.TEXT, 10)
        _wait(node, lambda: pub.get_subscription_count() >= 1, 60, "the recorder never matched")
        time.sleep(0.5)
        for i in range(500):
            pub.publish(String(data=f"s{i}"))
            time.sleep(0.004)
        time.sleep(0.1)
        os.kill(rec.pid, signal.SIGKILL)
        rec.wait(timeout=10)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    assert rec.returncode == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()  # nothing was closed: one open file
    done = subprocess.run(
        [sys.executable, str(RECORD), "--recover", str(bag)],
        env=ros_env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    got = [m.message.data for m in read_bag(bag)]
    assert got == [f"s{i}" for i in range(len(got))]  # a gap-free prefix, in order
    assert len(got) >= 475, f"{len(got)} of 500 kept"
    (mcap_file,) = bag.glob("*.mcap")
    with mcap_file.open("rb") as f:
        independent = [m.data for _, _, m in make_reader(f).iter_messages()]
    assert len(independent) == len(got)
    assert "recovered" not in done.stderr
