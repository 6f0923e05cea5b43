"""Crash-safe recording: a SIGKILLed recorder loses at most about one flush interval (0.1 s)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

ROOT = Path(__file__).resolve().parents[2]
RECORD = ROOT / "scripts" / "record.py"


def _publish_joint_states(n: int, rate_hz: float, env_ready: callable) -> list[float]:
    """Publish ``n`` JointStates at ``rate_hz`` once a subscriber matched; their send times."""
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from robostar_core import topics as T

    rclpy.init()
    node = Node("bag_test_publisher")
    pub = node.create_publisher(JointState, T.JOINT_STATES, T.qos_profile(T.JOINT_STATES))
    t_end = time.monotonic() + 60
    while pub.get_subscription_count() == 0:
        assert time.monotonic() < t_end, "the recorder never subscribed"
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)  # let the reliable match settle on both sides
    sent = []
    for i in range(n):
        msg = JointState(name=["j"], position=[float(i)])
        msg.header.stamp.sec = i
        pub.publish(msg)
        sent.append(time.monotonic())
        env_ready(i)
        time.sleep(1.0 / rate_hz)
    node.destroy_node()
    rclpy.try_shutdown()
    return sent


@pytest.mark.slow
def test_sigkill_of_the_recorder_loses_at_most_a_flush_interval(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    from robostar_core.bag import read_bag, reindex

    bag = tmp_path / "bag"
    proc = subprocess.Popen(
        [sys.executable, str(RECORD), "--out", str(bag), "--topics", "/joint_states"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    killed_at: list[float] = []

    def kill_after(i: int) -> None:
        if i == 499:  # after the 500th message, kill the recorder without warning
            time.sleep(0.05)
            os.kill(proc.pid, signal.SIGKILL)
            killed_at.append(time.monotonic())

    try:
        sent = _publish_joint_states(500, 200.0, kill_after)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    # read_bag works on the killed bag as it is (it recovers the open file first)
    got = [int(m.message.position[0]) for m in read_bag(bag)]
    assert got == sorted(got) and len(set(got)) == len(got)
    lost_from = min(set(range(500)) - set(got), default=500)
    assert got == list(range(lost_from)), "recovered messages are a prefix, no holes"
    lost_window = killed_at[0] - sent[lost_from] if lost_from < 500 else 0.0
    # flushed every 0.1 s (slack for a loaded machine)
    assert lost_window <= 0.5, f"lost the last {lost_window:.2f} s ({500 - lost_from} messages)"
    assert len(got) >= 500 - 0.5 * 200
    # rebuilding the metadata from the files alone gives the same messages
    (bag / "metadata.yaml").unlink()
    info = reindex(bag)
    assert info["message_count"] == len(got)
    assert [int(m.message.position[0]) for m in read_bag(bag)] == got


def test_recorder_splits_and_closes_in_process(tmp_path: Path, ros_env: dict[str, str]) -> None:
    """A clean close keeps every message; files rotate by duration; sqlite3 splits too."""
    import rclpy
    from rclpy.node import Node
    from std_msgs.msg import String

    from robostar_core import topics as T
    from robostar_core.bag import BagRecorder, read_bag

    rclpy.init()
    try:
        node = Node("bag_split_test")
        for storage in ("mcap", "sqlite3"):
            path = tmp_path / storage
            rec = BagRecorder(node, path, [T.TEXT], storage=storage, max_bag_duration_s=0.2)
            # a fresh publisher each time: /robostar/text is TRANSIENT_LOCAL, and an old one
            # would hand the second recorder its retained sentences
            pub = node.create_publisher(String, T.TEXT, T.qos_profile(T.TEXT))
            for i in range(12):
                pub.publish(String(data=f"s{i}"))
                t_end = time.monotonic() + 0.1
                while time.monotonic() < t_end:
                    rclpy.spin_once(node, timeout_sec=0.02)
            stats = rec.close()
            node.destroy_publisher(pub)
            assert stats.counts[T.TEXT] == 12
            assert len(rec.files) >= 3  # ~1.2 s of publishing in 0.2 s files
            assert not list(path.glob(".part-*"))
            assert [m.message.data for m in read_bag(path)] == [f"s{i}" for i in range(12)]
        node.destroy_node()
    finally:
        rclpy.try_shutdown()


@pytest.mark.slow
def test_sigint_mid_write_or_mid_split_still_finishes_the_bag(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """Ctrl-C lands wherever the recorder is (a write, a file rotation): the bag still closes.

    The recorder rotates files every 20 ms here, so most signals arrive inside a callback;
    each run must exit 0, print its count, and leave a bag holding exactly that many
    messages, in order, with no hidden part folder left behind. (Gaps are allowed here:
    /joint_states is BEST_EFFORT, and a recorder rotating files every 20 ms drops samples.)
    On the recorder that let rclpy raise KeyboardInterrupt inside its callbacks, the final
    close tripped over a file half-closed by the interrupted rotation (exit 1, no bag).
    """
    from robostar_core.bag import read_bag

    for run in range(4):
        bag = tmp_path / f"bag{run}"
        proc = subprocess.Popen(
            [
                sys.executable,
                str(RECORD),
                "--out",
                str(bag),
                "--topics",
                "/joint_states",
                "--max-bag-duration",
                "0.02",
            ],
            env=ros_env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )

        def interrupt_after(i: int, proc: subprocess.Popen = proc, run: int = run) -> None:
            if i == 150 + 37 * run:  # somewhere in the stream, a different place each run
                os.kill(proc.pid, signal.SIGINT)

        try:
            _publish_joint_states(300, 500.0, interrupt_after)
            out, _ = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == 0, out
        wrote = re.search(r"record: wrote (\d+) messages", out)
        assert wrote, out
        got = [int(m.message.position[0]) for m in read_bag(bag)]
        # (a floor only: each rotation rewrites metadata.yaml, which costs more as the files
        # pile up, so not all of the 500 Hz best-effort samples make it in)
        assert len(got) == int(wrote.group(1)) >= 20, (got, out)
        assert got == sorted(set(got)), got
        assert not list(bag.glob(".part-*")), out
