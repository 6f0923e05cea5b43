"""Fuzz the running graph: hostile messages on every subscribed topic, then one good sentence.

The real launched graph (scripts/launch.py: ASR, generator, retarget, and the MuJoCo sim or the
hardware bridge on the loopback fake G1) receives, on every topic one of its nodes subscribes
to, a few hundred messages from ``tests/graph/hostile.py`` (empty / huge / control-character
text, NaN / inf / huge numbers, empty / huge / wrong-length arrays, unknown joint names,
out-of-range token ids, zero fps and lengths). Afterwards a good sentence must be signed by
**the same processes** (no node died and was respawned) and every node must still be listed.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from tests.graph.graph_probe import GraphProbe
from tests.graph.hostile import hostile_messages
from tests.graph.test_end_to_end import Launch, say
from tests.models import tiny_generator_checkpoint as tiny_checkpoint

pytestmark = pytest.mark.slow  # `make test-fast` skips it (README "Layout")

pytest.importorskip("rclpy")
pytest.importorskip("mujoco")


def _bases() -> dict[str, object]:
    """A valid message for every topic the nodes subscribe to."""
    from robostar_msgs.msg import AudioChunk, MotionClip, SignTokens
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from robostar_sim.g1_motors import ARM_SDK_JOINTS

    tokens = SignTokens(
        utterance_id="fuzz-1",
        text="fuzz",
        model_id="fuzz",
        motion_fps=24.0,
        frames_per_token=4,
        body_vocab_size=96,
        hand_vocab_size=192,
        scale_divisors=[8, 4, 2, 1],
        scale_lengths=[1, 2, 4, 8],
        finest_length=8,
        finest_available=8,
        complete=True,
        body_tokens=[1] * 15,
        left_hand_tokens=[2] * 15,
        right_hand_tokens=[3] * 15,
    )
    clip = MotionClip(utterance_id="fuzz-2", text="clip", fps=24.0, num_frames=6, dim=133)
    clip.data = [0.0] * (6 * 133)
    ref = JointState(name=list(ARM_SDK_JOINTS[:4]), position=[0.0] * 4, velocity=[0.0] * 4)
    hand = JointState(name=[f"finger{f}_joint{j}" for f in range(1, 6) for j in range(1, 5)])
    hand.position = [0.1] * 20
    audio = AudioChunk(sample_rate=16000, channels=1, samples=[0] * 1600)
    return {
        "/robostar/text": String(data="hello my friend"),
        "/robostar/audio": audio,
        "/robostar/sign_tokens": tokens,
        "/robostar/motion": clip,
        "/robostar/joint_reference": ref,
        "/joint_states": ref,
        "/hand_left/joint_states": hand,
        "/hand_right/joint_states": hand,
    }


def _publish_hostile(topics: list[str], *, qos: dict[str, object]) -> int:
    """Publish every hostile variant on ``topics``; returns how many were sent."""
    import rclpy
    from rclpy.node import Node

    bases = _bases()
    rclpy.init()
    node = Node("fuzzer")
    sent = 0
    try:
        pubs = {t: node.create_publisher(type(bases[t]), t, qos[t]) for t in topics}
        t_end = time.monotonic() + 60
        while not all(p.get_subscription_count() > 0 for p in pubs.values()):
            assert time.monotonic() < t_end, {
                t: p.get_subscription_count() for t, p in pubs.items()
            }
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(0.5)
        for topic in topics:
            for _label, msg in hostile_messages(bases[topic]):
                pubs[topic].publish(msg)
                sent += 1
                rclpy.spin_once(node, timeout_sec=0.005)
        t_end = time.monotonic() + 3.0  # let reliable samples drain before the writer goes
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
        names = {n for n, _ in node.get_node_names_and_namespaces()}
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return sent, names


def _qos(topics: list[str]) -> dict[str, object]:
    from rclpy.qos import qos_profile_sensor_data

    from robostar_core import topics as T

    return {t: T.qos_profile(t) if t in T.TOPICS else qos_profile_sensor_data for t in topics}


CASES = {
    "sim": (
        ["--input", "speech"],
        ["asr", "generator", "retarget", "sim"],
        ["/robostar/text", "/robostar/audio", "/robostar/sign_tokens", "/robostar/motion",
         "/robostar/joint_reference", "/joint_states"],
        {"robostar_asr", "robostar_generator", "robostar_retarget", "robostar_sim"},
    ),
    "hardware": (
        ["--controller", "hardware", "--fake-robot", "-p", "hardware.armed=true"],
        ["generator", "retarget", "hardware", "fake_g1"],
        ["/robostar/joint_reference", "/hand_left/joint_states", "/hand_right/joint_states"],
        {"robostar_generator", "robostar_retarget", "robostar_bridge"},
    ),
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("controller", sorted(CASES))
def test_hostile_input_kills_no_node(
    tmp_path: Path, ros_env: dict[str, str], controller: str
) -> None:
    args, processes, topics, node_names = CASES[controller]
    ckpt = tiny_checkpoint(tmp_path / "gen")
    env = dict(ros_env, PYTHONUNBUFFERED="1")
    launch = Launch(
        [*args, "--domain-id", env["ROS_DOMAIN_ID"], "-p", f"generator.checkpoint={ckpt}",
         "-p", f"retarget.checkpoint={ckpt}"],
        env,
    )  # fmt: skip
    try:
        with GraphProbe() as probe:  # models loaded (the graph's state, not the log)
            launch.wait_ready(
                probe, "generator", "retarget", *(["asr"] if controller == "sim" else [])
            )
        before = {name: launch.pids(name) for name in processes}
        assert all(len(p) == 1 for p in before.values()), before
        sent, listed = _publish_hostile(topics, qos=_qos(topics))
        assert sent >= 20 * len(topics)
        done = say("thank you my friend", env)
        assert done.returncode == 0, done.stdout + done.stderr + launch.log[-6000:]
        after = {name: launch.pids(name) for name in processes}
        assert after == before, f"a node was respawned:\n{launch.log[-6000:]}"
        assert "exited with code" not in launch.log, launch.log[-6000:]
        assert node_names <= listed, listed
        assert "Traceback" not in launch.log, launch.log[-6000:]
    finally:
        launch.stop()
