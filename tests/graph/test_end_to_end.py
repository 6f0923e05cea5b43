"""End to end over real DDS, real processes, no fakes: launch -> say -> robot moves -> bag.

The graph runs a real (small, untrained) generator checkpoint built here: this test checks
the product's plumbing and contracts, not the model's quality (the evaluation suite does).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tests.graph.graph_probe import GraphProbe
from tests.models import tiny_generator_checkpoint as tiny_checkpoint

pytestmark = pytest.mark.slow  # `make test-fast` skips it (README "Layout")

pytest.importorskip("rclpy")
pytest.importorskip("mujoco")

ROOT = Path(__file__).resolve().parents[2]
LAUNCH = ROOT / "scripts" / "launch.py"
SAY = ROOT / "scripts" / "say.py"


class Launch:
    """scripts/launch.py as a subprocess, its output collected line by line."""

    def __init__(self, args: list[str], env: dict[str, str]) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(LAUNCH), *args],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        )
        self.lines: list[str] = []
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)

    @property
    def log(self) -> str:
        return "".join(self.lines)

    def pids(self, name: str) -> list[int]:
        return [int(p) for p in re.findall(rf"\[{name}\] started \(pid (\d+)", self.log)]

    def wait_for(self, pattern: str, timeout: float) -> None:
        t_end = time.monotonic() + timeout
        while not re.search(pattern, self.log):
            assert time.monotonic() < t_end, f"timed out waiting for {pattern!r}:\n{self.log}"
            assert self.proc.poll() is None, f"launcher exited:\n{self.log}"
            time.sleep(0.1)

    def alive(self) -> None:
        assert self.proc.poll() is None, f"launcher exited:\n{self.log}"

    def wait_ready(self, probe: GraphProbe, *names: str, timeout: float = 120) -> dict:
        """Wait until every named node has its ready endpoint in the graph (its model loaded,
        :mod:`tests.graph.graph_probe`); returns their GIDs by name."""
        return {
            n: probe.wait_ready(n, timeout=timeout, check=self.alive, log=lambda: self.log)
            for n in names
        }

    def stop(self) -> float:
        t0 = time.monotonic()
        self.proc.send_signal(signal.SIGINT)
        self.proc.wait(timeout=20)
        self._t.join(timeout=5)
        return time.monotonic() - t0


def wait_until_retarget_ready(
    launch: Launch, probe: GraphProbe, before: set[bytes], n: int, timeout: float = 120
) -> None:
    """Wait for the n-th retarget node (n = 2: the first respawn): its token subscription in
    the graph with a GID not in ``before`` (the earlier node's), then matched with the
    generator's token publisher. The match is DDS discovery on the node's own side, which the
    graph does not show: that one step still reads the node's log line (the topic's
    TRANSIENT_LOCAL history covers the generator's side)."""
    probe.wait_ready("retarget", other_than=before, timeout=timeout, check=launch.alive)
    t_end = time.monotonic() + timeout
    while len(re.findall(r"\[retarget\] .*matched a token publisher", launch.log)) < n:
        assert time.monotonic() < t_end, f"retarget #{n} not matched:\n{launch.log[-4000:]}"
        launch.alive()
        time.sleep(0.1)
    time.sleep(0.5)


def say(text: str, env: dict[str, str], timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            str(SAY),
            "--wait",
            "--timeout",
            str(timeout),
            "--discovery-timeout",
            "60",
            "--json",
            text,
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout + 90,
    )


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def _streamed_at_tempo(detail: str) -> tuple[int, float, float]:
    """(frames, lowest, highest tempo) of a retarget FINISHED event's detail, "56 frames streamed
    at tempo 1.00; ..." or "... at tempo 1.04-1.30; ..." (what :class:`RetargetService` reports,
    to two decimals)."""
    import re

    m = re.match(r"(\d+) frames streamed at tempo ([\d.]+)(?:-([\d.]+))?", detail)
    assert m, detail
    lo = float(m[2])
    hi = float(m[3]) if m[3] else lo
    # two decimals (and a range narrower than 0.005 printed as one value): widen by that; a
    # tempo is never below 1
    return int(m[1]), max(1.0, lo - 0.005), hi + 0.005


def check_bag(bag: Path, ckpt: Path, sentences: list[str], log: str = "") -> None:
    import torch

    from robostar_core.bag import read_bag
    from robostar_core.events import EventState
    from robostar_generator.tokenizer import MotionTokenizer, StreamingDecoder

    msgs = list(read_bag(bag))
    by_topic: dict[str, list] = {}
    for m in msgs:
        by_topic.setdefault(m.topic, []).append(m)
    for topic in (
        "/robostar/text",
        "/robostar/sign_tokens",
        "/robostar/motion_decoded",
        "/robostar/joint_reference",
        "/joint_states",
        "/robostar/events",
    ):
        assert by_topic.get(topic), f"{topic} missing from the bag: {sorted(by_topic)}"
    texts = [m.message.data for m in by_topic["/robostar/text"]]
    assert texts == sentences, ({t: len(v) for t, v in by_topic.items()}, log[-3000:])
    for ms in by_topic.values():  # receive times are monotonic
        t = [m.timestamp_ns for m in ms]
        assert t == sorted(t)

    tok = MotionTokenizer.load(ckpt / "tokenizer.pt").eval()
    complete = [m.message for m in by_topic["/robostar/sign_tokens"] if m.message.complete]
    decoded = {m.message.utterance_id: m.message for m in by_topic["/robostar/motion_decoded"]}
    refs = by_topic["/robostar/joint_reference"]
    events = [m.message for m in by_topic["/robostar/events"]]
    assert len(complete) == len(sentences)
    first_chunk: dict[str, float] = {}  # the lag policy counts from text_received
    for m in by_topic["/robostar/sign_tokens"]:
        stamp = m.message.header.stamp.sec + 1e-9 * m.message.header.stamp.nanosec
        first_chunk.setdefault(m.message.utterance_id, stamp)
    for st in complete:  # the text arrived before its first tokens were produced, not long
        assert 0.0 <= first_chunk[st.utterance_id] - st.text_received < 10.0, st.text_received
    for st in complete:
        L = st.finest_length
        finest = {
            p: np.asarray(getattr(st, f"{p}_tokens"))[-L:]
            for p in ("body", "left_hand", "right_hand")
        }
        dec = StreamingDecoder(tok)
        with torch.no_grad():
            frames = np.concatenate([dec.push(finest), dec.finish()])
        clip = decoded[st.utterance_id]
        np.testing.assert_allclose(
            np.asarray(clip.data).reshape(clip.num_frames, 133), frames, atol=1e-4
        )
        mine = [r for r in refs if r.message.header.frame_id == st.utterance_id]
        # the bag holds every reference the retarget stage says it streamed; at tempo 1 that is
        # one per decoded frame (same fps). A loaded machine can put a sentence behind its
        # speaker, and the lag policy then re-times it faster (fewer references, first and last
        # pose kept), as its FINISHED event says.
        [done] = [
            e.detail
            for e in events
            if e.stage == "retarget"
            and e.state == EventState.FINISHED
            and e.utterance_id == st.utterance_id
        ]
        streamed, lo, hi = _streamed_at_tempo(done)
        assert len(mine) == streamed, done
        # TempoWarp: output samples r_k apart in [lo, hi] input frames from frame 0 while inside
        # the N input frames, then the last input frame if no sample hit it
        n_in = clip.num_frames
        assert (n_in - 1) / hi - 1 < len(mine) - 1 <= (n_in - 1) / lo + 1, (done, n_in)
        stamps = [r.message.header.stamp.sec + 1e-9 * r.message.header.stamp.nanosec for r in mine]
        # the scheduler's contract: frames 1/fps apart, except where decoding fell behind
        # (a stall: the rest of the sentence is delayed, never squeezed or skipped)
        gaps = np.diff(stamps)
        assert (gaps >= 1 / 24.0 - 2e-3).all(), gaps.min()
        assert np.mean(np.abs(gaps - 1 / 24.0) < 2e-3) >= 0.8, gaps
    q = np.array([m.message.position for m in by_topic["/joint_states"]])
    assert np.ptp(q, axis=0).max() > 0.02, "the robot never moved"


@pytest.mark.slow
def test_graph_end_to_end_with_recording_and_respawn(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    ckpt = tiny_checkpoint(tmp_path / "gen")
    bag = tmp_path / "bag"
    env = dict(ros_env, PYTHONUNBUFFERED="1")
    launch = Launch(
        [
            "--record",
            str(bag),
            "--domain-id",
            env["ROS_DOMAIN_ID"],
            "-p",
            f"generator.checkpoint={ckpt}",
            "-p",
            f"retarget.checkpoint={ckpt}",
            "--grace",
            "3",
        ],
        env,
    )
    sentences = ["hello my friend", "where is the library"]
    probe = GraphProbe()
    try:
        ready = launch.wait_ready(probe, "generator", "retarget")  # models loaded
        first = say(sentences[0], env)
        assert first.returncode == 0, first.stdout + first.stderr + launch.log

        # kill the retarget node: the launcher respawns it and the next sentence still works
        [pid] = launch.pids("retarget")
        os.kill(pid, signal.SIGKILL)
        launch.wait_for(r"\[retarget\] started \(pid \d+, start #2\)", 30)
        wait_until_retarget_ready(launch, probe, ready["retarget"], 2)  # the respawned node
        second = say(sentences[1], env)
        assert second.returncode == 0, second.stdout + second.stderr + launch.log
        all_pids = [p for n in ("generator", "retarget", "sim", "recorder") for p in launch.pids(n)]
    finally:
        probe.close()
        took = launch.stop()
    assert took < 10, f"stopping took {took:.1f} s"
    assert not [p for p in all_pids if alive(p)], "orphaned node processes"
    assert "record: wrote" in launch.log, launch.log
    check_bag(bag, ckpt, sentences, launch.log)


@pytest.mark.slow
def test_graph_end_to_end_on_the_hardware_bridge_with_the_fake_robot(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """The same sentence path, with --controller hardware against the loopback fake G1."""
    ckpt = tiny_checkpoint(tmp_path / "gen")
    bag = tmp_path / "bag"
    env = dict(ros_env, PYTHONUNBUFFERED="1")
    launch = Launch(
        [
            "--controller",
            "hardware",
            "--fake-robot",
            "--record",
            str(bag),
            "--domain-id",
            env["ROS_DOMAIN_ID"],
            "-p",
            f"generator.checkpoint={ckpt}",
            "-p",
            f"retarget.checkpoint={ckpt}",
            "-p",
            "hardware.armed=true",
        ],
        env,
    )
    sentences = ["thank you very much"]
    try:
        with GraphProbe() as probe:
            launch.wait_ready(probe, "generator", "retarget")
        done = say(sentences[0], env)
        assert done.returncode == 0, done.stdout + done.stderr + launch.log
        assert launch.pids("fake_g1") and launch.pids("hardware")
    finally:
        launch.stop()
    assert "record: wrote" in launch.log, launch.log
    check_bag(bag, ckpt, sentences, launch.log)
