"""Fingerspelling across live nodes: the generator marks the unknown word, the retarget node
splices it into the motion it decodes, and the generator's ``fingerspell`` parameter turns it
off. Real processes on real DDS, a tiny untrained checkpoint with a two-word dictionary."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.graph.test_input_qos import EventProbe, _stop, _wait_matched
from tests.models import tiny_generator_with_dictionary

rclpy = pytest.importorskip("rclpy")

pytestmark = pytest.mark.slow


def _start(module: str, ckpt: Path, env: dict[str, str], *params: str) -> subprocess.Popen:
    args = [sys.executable, "-m", module, "--ros-args", "-p", f"checkpoint:={ckpt}"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(
        args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def test_the_robot_fingerspells_a_name_the_dictionary_lacks(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    from robostar_msgs.msg import MotionClip, SignTokens
    from std_msgs.msg import String

    from robostar_core import topics as T
    from robostar_core.interfaces import motion_from_clip_msg
    from robostar_core.motion.fingerspelling import read_letters

    ckpt = tiny_generator_with_dictionary(tmp_path / "gen", ("MY", "NAME"))
    gen = _start("robostar_generator.node", ckpt, ros_env)
    ret = _start("robostar_retarget.node", ckpt, ros_env)
    probe = EventProbe("fingerspell_probe")
    tokens: list = []
    clips: list = []
    probe.node.create_subscription(
        SignTokens, T.SIGN_TOKENS, tokens.append, T.qos_profile(T.SIGN_TOKENS)
    )
    probe.node.create_subscription(
        MotionClip, T.MOTION_DECODED, clips.append, T.qos_profile(T.MOTION_DECODED)
    )
    logs = ""
    try:
        pub = probe.node.create_publisher(String, T.TEXT, 10)
        _wait_matched(probe, pub)
        # the retarget node subscribes to the tokens once its decoder is loaded
        assert probe.spin(120, until=lambda: probe.node.count_subscribers(T.SIGN_TOKENS) >= 2)
        probe.spin(1.0)
        pub.publish(String(data="My name is Zoe"))
        assert probe.spin(120, until=lambda: bool(clips)), "no decoded motion"
        last = [m for m in tokens if m.complete][-1]
        assert list(last.spelled_words) == ["Zoe"] and last.text == "My name is Zoe"
        data, _ = motion_from_clip_msg(clips[-1])
        assert len(data) > last.finest_length * last.frames_per_token + 3 * 6  # letters added
        read = "".join(read_letters(data))
        assert "ZOE" in read, read  # the three letters in a row, nothing between them

        logs += _stop(gen)  # the same sentence with fingerspelling off
        gen = _start("robostar_generator.node", ckpt, ros_env, "fingerspell:=false")
        tokens.clear()
        _wait_matched(probe, pub)
        pub.publish(String(data="My name is Zoe"))
        assert probe.spin(120, until=lambda: any(m.complete for m in tokens)), "no tokens"
        assert [list(m.spelled_words) for m in tokens] == [[]] * len(tokens)
    finally:
        probe.close()
        logs += _stop(gen) + _stop(ret)
    assert "Traceback" not in logs, logs[-3000:]
    assert np.isfinite(data).all()
