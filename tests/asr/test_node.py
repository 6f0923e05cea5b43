"""The ASR node publishes one /robostar/text message per utterance (real DDS, subprocess)."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from robostar_asr.audio import float_to_int16
from tests.asr.conftest import low_noise

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("robostar_msgs.msg")


def _start_node(ros_env: dict[str, str], *params: str) -> subprocess.Popen:
    args = [sys.executable, "-m", "robostar_asr.node", "--ros-args"]
    for prm in params:
        args += ["-p", prm]
    return subprocess.Popen(args, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)  # fmt: skip


def _stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    try:
        out, _ = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out or ""


def _stream(test_clips, n: int) -> tuple[np.ndarray, list[str]]:
    parts = [low_noise(1.0)]
    texts = []
    for text, audio in test_clips[:n]:
        parts += [audio, low_noise(1.2, seed=len(parts))]
        texts.append(text)
    return np.concatenate(parts), texts


def test_node_publishes_one_message_per_utterance_and_drops_bad_chunks(
    ros_env: dict[str, str], adapted_model, test_clips
) -> None:
    from rclpy.node import Node
    from robostar_msgs.msg import AudioChunk, PipelineEvent
    from std_msgs.msg import String

    from robostar_core import topics as T

    stream, texts = _stream(test_clips, 2)
    pcm = float_to_int16(stream)
    proc = _start_node(ros_env, "source:=topic", f"lm:={adapted_model.lm_path}",
                       f"dict:={adapted_model.dict_path}")  # fmt: skip
    rclpy.init()
    node = Node("asr_node_test")
    got: list[str] = []
    events: list[PipelineEvent] = []
    try:
        pub = node.create_publisher(AudioChunk, T.AUDIO, T.qos_profile(T.AUDIO))
        node.create_subscription(String, T.TEXT, lambda m: got.append(m.data),
                                 T.qos_profile(T.TEXT))  # fmt: skip
        node.create_subscription(PipelineEvent, T.EVENTS, events.append, T.qos_profile(T.EVENTS))
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 or node.count_publishers(T.TEXT) == 0:
            assert time.monotonic() < deadline, "ASR node did not come up:\n" + _stop(proc)
            rclpy.spin_once(node, timeout_sec=0.1)
        settle = time.monotonic() + 1.5  # let discovery finish on the node's side too
        while time.monotonic() < settle:
            rclpy.spin_once(node, timeout_sec=0.1)
        bad = AudioChunk(sample_rate=0, channels=1, samples=[1, 2, 3])
        pub.publish(bad)
        pub.publish(AudioChunk(sample_rate=16000, channels=2, samples=[1, 2, 3]))  # odd count
        n = 1600  # 0.1 s chunks, streamed faster than real time
        for i in range(0, pcm.size, n):
            pub.publish(AudioChunk(sample_rate=16000, channels=1, samples=pcm[i : i + n].tolist()))
            rclpy.spin_once(node, timeout_sec=0.0)
        deadline = time.monotonic() + 20
        while len(got) < len(texts) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        t_end = time.monotonic() + 1.0  # any extra (wrong) message would arrive by now
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        log = _stop(proc)
    assert len(got) == len(texts), f"got {got!r} for {texts!r}\n{log}"
    # published as sentences: capital first letter, final punctuation (restore_punctuation)
    assert all(t[:1].isupper() and t[-1] in ".?" for t in got), got
    assert all(g for g in got)
    assert log.count("dropped bad audio chunk") == 2, log
    finished = [e for e in events if e.stage == "asr" and e.state == PipelineEvent.FINISHED]
    assert [e.text for e in finished] == got
    assert all("endpoint_to_text_s=" in e.detail for e in finished)


def test_node_transcribes_a_file_source_choosing_the_lm_per_utterance(
    ros_env: dict[str, str], corpus, test_clips, tmp_path: Path
) -> None:
    """The default lm=auto: both LMs on every utterance, the choice logged with both texts."""
    import soundfile as sf
    from rclpy.node import Node
    from std_msgs.msg import String

    from robostar_asr.domain import DomainText
    from robostar_core import topics as T

    stream, texts = _stream(test_clips, 2)
    wav = tmp_path / "two.wav"
    sf.write(str(wav), np.repeat(stream[:, None], 2, axis=1), 16000)  # stereo file
    rclpy.init()
    node = Node("asr_file_test")
    got: list[str] = []
    node.create_subscription(String, T.TEXT, lambda m: got.append(m.data), T.qos_profile(T.TEXT))
    proc = _start_node(
        ros_env,
        "source:=file",
        f"file:={wav}",
        "realtime:=true",
        f"domain:={DomainText(tuple(corpus[0]), ()).save(tmp_path / 'domain.json')}",
    )
    try:
        deadline = time.monotonic() + 40
        while len(got) < len(texts) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        t_end = time.monotonic() + 1.0
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        log = _stop(proc)
    assert len(got) == len(texts), f"got {got!r} for {texts!r}\n{log}"
    assert "lm=auto" in log
    choices = [ln for ln in log.splitlines() if "model=" in ln and "p_generic=" in ln]
    assert len(choices) == len(texts), log
    assert all("adapted '" in ln and "generic '" in ln for ln in choices)


def test_node_refuses_runtime_parameter_changes(ros_env: dict[str, str], adapted_model) -> None:
    """The parameters configure a recogniser built once: a change is refused, never ignored."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from rclpy.node import Node

    proc = _start_node(ros_env, "source:=topic", f"lm:={adapted_model.lm_path}",
                       f"dict:={adapted_model.dict_path}")  # fmt: skip
    rclpy.init()
    node = Node("asr_param_probe")
    try:
        client = node.create_client(SetParameters, "/robostar_asr/set_parameters")
        assert client.wait_for_service(timeout_sec=90.0), "ASR node never came up"
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.9)
        future = client.call_async(
            SetParameters.Request(parameters=[Parameter(name="hangover_s", value=value)])
        )
        rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
        [result] = future.result().results
        assert not result.successful and "read-only" in result.reason.lower()
        assert proc.poll() is None
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        _stop(proc)
