"""The user-facing inputs hear every ordinary publisher, once, and never replay stale sentences.

A live generator node (real process, tiny untrained checkpoint) receives sentences from a
default-QoS rclpy publisher (RELIABLE, VOLATILE: what ``ros2 topic pub`` and
``create_publisher(String, topic, 10)`` give), a BEST_EFFORT one, a TRANSIENT_LOCAL one
and ``say.py``; each must be queued exactly once. A live retarget node receives a MotionClip
from a default-QoS publisher. A sentence published TRANSIENT_LOCAL longer ago than the topic's
lifespan is not performed by a generator that starts afterwards.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from tests.graph.test_end_to_end import SAY
from tests.models import tiny_generator_checkpoint as tiny_checkpoint

rclpy = pytest.importorskip("rclpy")

pytestmark = pytest.mark.slow


class EventProbe:
    def __init__(self, name: str) -> None:
        from rclpy.node import Node
        from robostar_msgs.msg import PipelineEvent

        from robostar_core import topics as T

        rclpy.init()
        self.node = Node(name)
        self.events: list = []
        self.node.create_subscription(
            PipelineEvent, T.EVENTS, self.events.append, T.qos_profile(T.EVENTS)
        )

    def spin(self, seconds: float, until=None) -> bool:
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            rclpy.spin_once(self.node, timeout_sec=0.05)
            if until is not None and until():
                return True
        return until is None

    def queued(self, stage: str = "generator") -> Counter:
        return Counter(e.text for e in self.events if e.stage == stage and e.state == 0)

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()


def _node(module: str, ckpt: Path, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", module, "--ros-args", "-p", f"checkpoint:={ckpt}"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


def _stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    try:
        return proc.communicate(timeout=20)[0]
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.communicate()[0]


def _wait_matched(probe: EventProbe, pub) -> None:
    assert probe.spin(60, until=lambda: pub.get_subscription_count() > 0), "never matched"
    probe.spin(0.5)


def test_generator_hears_every_publisher_kind_exactly_once(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from robostar_core import topics as T

    ckpt = tiny_checkpoint(tmp_path / "gen")
    gen = _node("robostar_generator.node", ckpt, ros_env)
    probe = EventProbe("qos_probe")
    kinds = {
        "default": 10,  # RELIABLE + VOLATILE
        "best effort": QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
        "transient local": T.qos_profile(T.TEXT),
        "transient local best effort": QoSProfile(
            depth=10,
            reliability=ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        ),
    }
    try:
        for kind, qos in kinds.items():
            pub = probe.node.create_publisher(String, T.TEXT, qos)
            _wait_matched(probe, pub)
            pub.publish(String(data=f"hello from a {kind} publisher"))
            assert probe.spin(
                30, until=lambda k=kind: probe.queued()[f"hello from a {k} publisher"]
            )
            probe.node.destroy_publisher(pub)
        said = subprocess.run(
            [sys.executable, str(SAY), "--discovery-timeout", "60", "hello from say"],
            env=ros_env, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert said.returncode == 0, said.stdout + said.stderr
        assert probe.spin(30, until=lambda: probe.queued()["hello from say"])
        probe.spin(2.0)  # any duplicate delivery would have arrived by now
    finally:
        probe.close()
        out = _stop(gen)
    counts = probe.queued()
    expected = [f"hello from a {k} publisher" for k in kinds] + ["hello from say"]
    assert {t: counts[t] for t in expected} == dict.fromkeys(expected, 1), (counts, out[-2000:])


def test_a_default_publisher_alone_sees_no_incompatible_qos(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """The generator makes its transient-local and best-effort subscriptions only for publishers
    that need them: a plain default publisher is matched and heard, and DDS reports no
    incompatible QoS to it (the generator's transient-local one used to)."""
    from rclpy.event_handler import PublisherEventCallbacks
    from std_msgs.msg import String

    from robostar_core import topics as T

    ckpt = tiny_checkpoint(tmp_path / "gen")
    gen = _node("robostar_generator.node", ckpt, ros_env)
    probe = EventProbe("qos_probe_default")
    incompatible: list = []
    try:
        pub = probe.node.create_publisher(
            String, T.TEXT, 10,
            event_callbacks=PublisherEventCallbacks(incompatible_qos=incompatible.append),
        )  # fmt: skip
        _wait_matched(probe, pub)
        pub.publish(String(data="hello from a plain publisher"))
        assert probe.spin(30, until=lambda: probe.queued()["hello from a plain publisher"])
        probe.spin(2.0)
    finally:
        probe.close()
        _stop(gen)
    assert probe.queued()["hello from a plain publisher"] == 1
    assert incompatible == [], [(e.total_count, e.last_policy_kind) for e in incompatible]


def test_retarget_hears_a_default_qos_motion_clip(tmp_path: Path, ros_env: dict[str, str]) -> None:
    from robostar_msgs.msg import MotionClip

    from robostar_core import topics as T

    ckpt = tiny_checkpoint(tmp_path / "gen")
    node = _node("robostar_retarget.node", ckpt, ros_env)
    probe = EventProbe("qos_probe_clip")
    try:
        pub = probe.node.create_publisher(MotionClip, T.MOTION, 10)  # RELIABLE + VOLATILE
        _wait_matched(probe, pub)
        clip = MotionClip(utterance_id="clip-qos", text="a clip", fps=24.0, num_frames=12, dim=133)
        clip.data = [0.0] * (12 * 133)
        pub.publish(clip)
        started = lambda: [e for e in probe.events if e.utterance_id == "clip-qos" and e.state == 1]  # noqa: E731
        assert probe.spin(60, until=lambda: bool(started()))
        probe.spin(2.0)
        assert len(started()) == 1
    finally:
        probe.close()
        _stop(node)


def test_a_stale_retained_sentence_is_not_performed(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """TRANSIENT_LOCAL replays to late joiners only within the 10 s lifespan."""
    from std_msgs.msg import String

    from robostar_core import topics as T

    ckpt = tiny_checkpoint(tmp_path / "gen")
    probe = EventProbe("qos_probe_stale")
    pub = probe.node.create_publisher(String, T.TEXT, T.qos_profile(T.TEXT))
    pub.publish(String(data="an old sentence"))
    probe.spin(T.TOPICS[T.TEXT].lifespan_s + 1.0)  # the sample expires while nobody listens
    pub.publish(String(data="a fresh sentence"))
    gen = _node("robostar_generator.node", ckpt, ros_env)
    try:
        assert probe.spin(90, until=lambda: probe.queued()["a fresh sentence"])
        probe.spin(2.0)
    finally:
        probe.close()
        out = _stop(gen)
    assert probe.queued()["an old sentence"] == 0, out[-2000:]


def _states(probe: EventProbe, stage: str) -> set[int]:
    return {e.state for e in probe.events if e.stage == stage}


def test_generator_logs_every_event_severity_in_one_live_process(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """QUEUED/STARTED/FINISHED (INFO) and FAILED (WARN), twice each, through one process.

    rclpy remembers the severity of each logging call site; one site used for both once killed
    the node on its first failure after a success.
    """
    from std_msgs.msg import String

    from robostar_core import topics as T

    ckpt = tiny_checkpoint(tmp_path / "gen")
    gen = _node("robostar_generator.node", ckpt, ros_env)
    probe = EventProbe("severity_probe_gen")

    def ended() -> list:
        return [e for e in probe.events if e.stage == "generator" and e.state in (2, 3)]

    try:
        pub = probe.node.create_publisher(String, T.TEXT, 10)
        _wait_matched(probe, pub)
        for k, text in enumerate(["thank you", "", "my friend", "   "]):
            pub.publish(String(data=text))
            # each sentence ends in exactly one FINISHED or FAILED event
            assert probe.spin(60, until=lambda n=k + 1: len(ended()) >= n), probe.events
        probe.spin(1.0)
        alive = gen.poll() is None
    finally:
        probe.close()
        out = _stop(gen)
    assert alive, out[-3000:]
    assert {0, 1, 2, 3} <= _states(probe, "generator"), out[-3000:]
    assert sum(e.state == 3 for e in probe.events if e.stage == "generator") == 2
    assert sum(e.state == 2 for e in probe.events if e.stage == "generator") == 2
    assert "Logger severity" not in out and "Traceback" not in out, out[-3000:]


def test_retarget_logs_every_event_severity_in_one_live_process(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """A good clip (STARTED/FINISHED, INFO), a malformed one (FAILED, WARN), twice, one process."""
    from robostar_msgs.msg import MotionClip

    from robostar_core import topics as T

    ckpt = tiny_checkpoint(tmp_path / "gen")
    node = _node("robostar_retarget.node", ckpt, ros_env)
    probe = EventProbe("severity_probe_retarget")

    def clip(uid: str, frames: int, values: int) -> MotionClip:
        msg = MotionClip(utterance_id=uid, text=uid, fps=24.0, num_frames=frames, dim=133)
        msg.data = [0.0] * values
        return msg

    def ended(uid: str) -> list:
        return [e for e in probe.events if e.utterance_id == uid and e.state in (2, 3)]

    try:
        pub = probe.node.create_publisher(MotionClip, T.MOTION, 10)
        _wait_matched(probe, pub)
        for uid, frames, values in [
            ("good-1", 12, 12 * 133),
            ("bad-1", 12, 5),  # data shorter than num_frames x dim
            ("good-2", 12, 12 * 133),
            ("bad-2", 0, 0),
        ]:
            pub.publish(clip(uid, frames, values))
            assert probe.spin(90, until=lambda u=uid: bool(ended(u))), (uid, probe.events)
        alive = node.poll() is None
    finally:
        probe.close()
        out = _stop(node)
    assert alive, out[-3000:]
    assert [ended(u)[0].state for u in ("good-1", "bad-1", "good-2", "bad-2")] == [2, 3, 2, 3]
    assert "Logger severity" not in out and "Traceback" not in out, out[-3000:]


def test_token_history_reaches_a_late_retarget_subscription_within_the_lifespan_only(
    ros_env: dict[str, str],
) -> None:
    """/robostar/sign_tokens as the retarget node subscribes to it: tokens the generator
    published before discovery had matched the two (here: before the subscription existed) are
    received, once, if younger than the 2 s lifespan; older ones (what a respawned node would
    find) never; the match is reported."""
    from robostar_msgs.msg import SignTokens

    from robostar_core import topics as T
    from robostar_core.rosmain import subscribe_any_publisher

    probe = EventProbe("qos_probe_tokens")
    pub = probe.node.create_publisher(SignTokens, T.SIGN_TOKENS, T.qos_profile(T.SIGN_TOKENS))
    pub.publish(SignTokens(utterance_id="tok-old"))
    probe.spin(T.TOPICS[T.SIGN_TOKENS].lifespan_s + 1.0)  # expires while nobody listens
    pub.publish(SignTokens(utterance_id="tok-fresh"))
    probe.spin(0.5)
    got, matched = [], []
    late = rclpy.create_node("late_retarget")
    try:
        subscribe_any_publisher(
            late, SignTokens, T.SIGN_TOKENS, lambda m: got.append(m.utterance_id),
            on_matched=matched.append,
        )  # fmt: skip
        t_end = time.monotonic() + 30
        while time.monotonic() < t_end and not (got and matched):
            rclpy.spin_once(late, timeout_sec=0.05)
            probe.spin(0.01)
        t_end = time.monotonic() + 2.0  # any duplicate would have arrived by now
        while time.monotonic() < t_end:
            rclpy.spin_once(late, timeout_sec=0.05)
    finally:
        late.destroy_node()
        probe.close()
    assert got == ["tok-fresh"] and matched == [1]


def test_wait_for_publisher_needs_the_named_nodes_publisher(ros_env: dict[str, str]) -> None:
    """say.py --wait matches the retarget node's events publisher before it publishes: the
    wait fails within its timeout while only another node publishes, succeeds once the named
    one does."""
    from robostar_msgs.msg import PipelineEvent

    from robostar_core import topics as T
    from robostar_core.rosmain import wait_for_publisher

    probe = EventProbe("qos_probe_wait")
    sub = next(iter(probe.node.subscriptions))
    other = rclpy.create_node("some_other_node")
    named = None
    try:
        other.create_publisher(PipelineEvent, T.EVENTS, T.qos_profile(T.EVENTS))
        t0 = time.monotonic()
        assert not wait_for_publisher(
            probe.node, sub, T.EVENTS, node_name="robostar_retarget", timeout=1.0
        )
        assert time.monotonic() - t0 < 5.0
        named = rclpy.create_node("robostar_retarget")
        named.create_publisher(PipelineEvent, T.EVENTS, T.qos_profile(T.EVENTS))
        assert wait_for_publisher(
            probe.node, sub, T.EVENTS, node_name="robostar_retarget", timeout=30.0
        )
    finally:
        for n in (other, named):
            if n is not None:
                n.destroy_node()
        probe.close()
