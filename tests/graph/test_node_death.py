"""A node killed mid-sentence: the controller holds, then damps to a stop; the launcher
respawns the node and the next sentence is signed.

Runs with the MuJoCo sim and with the hardware bridge on the loopback fake G1. The safe stop
is asserted from /joint_states alone, as an operator watching the robot would see it.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tests.graph.graph_probe import GraphProbe
from tests.graph.test_end_to_end import Launch, say, wait_until_retarget_ready
from tests.models import tiny_generator_checkpoint as tiny_checkpoint

pytestmark = pytest.mark.slow  # `make test-fast` skips it (README "Layout")

pytest.importorskip("rclpy")
pytest.importorskip("mujoco")


class JointStateWatch:
    """Collects (receive time, header stamp, positions, velocities) of /joint_states in a thread.

    /joint_states is reliable with a history of 10: a watcher starved of CPU for longer than
    that loses samples, so motion between samples is judged per second of header stamp."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.node import Node
        from sensor_msgs.msg import JointState

        from robostar_core import topics as T

        rclpy.init()
        self.node = Node("death_watch")
        self.samples: list[tuple[float, float, np.ndarray, np.ndarray, list[str]]] = []
        self.node.create_subscription(
            JointState, T.JOINT_STATES, self._on_state, T.qos_profile(T.JOINT_STATES)
        )
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _on_state(self, msg) -> None:
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        q, dq = np.array(msg.position), np.array(msg.velocity)
        self.samples.append((time.monotonic(), stamp, q, dq, list(msg.name)))

    def _spin(self) -> None:
        import rclpy

        while not self._stop.is_set():
            rclpy.spin_once(self.node, timeout_sec=0.05)

    def window(self, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """(stamps [s], positions [rad], velocities [rad/s], names) received in [t0, t1)."""
        rows = [s for s in self.samples if t0 <= s[0] < t1]
        assert rows, f"no /joint_states between {t0:.2f} and {t1:.2f}"
        stamps = np.array([r[1] for r in rows])
        return stamps, np.stack([r[2] for r in rows]), np.stack([r[3] for r in rows]), rows[-1][4]

    def close(self) -> None:
        import rclpy

        self._stop.set()
        self._thread.join(timeout=5)
        self.node.destroy_node()
        rclpy.try_shutdown()


# (launch arguments, seconds after the kill by which the arms must be still). With the bridge on
# rt/arm_sdk the damped stop is followed by the blend weight fading out over ramp_in_s (2 s):
# Unitree's own controller (the fake G1's) takes the arms back to its pose and settles them.
CASES = {
    "sim": ([], 3.0),
    "hardware": (["--controller", "hardware", "--fake-robot", "-p", "hardware.armed=true"], 6.0),
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("controller", sorted(CASES))
def test_retarget_killed_mid_sentence_stops_safely_and_recovers(
    tmp_path: Path, ros_env: dict[str, str], controller: str
) -> None:
    import subprocess
    import sys

    from tests.graph.test_end_to_end import SAY

    args, settle = CASES[controller]
    ckpt = tiny_checkpoint(tmp_path / "gen")
    env = dict(ros_env, PYTHONUNBUFFERED="1")
    launch = Launch(
        [*args, "--domain-id", env["ROS_DOMAIN_ID"], "-p", f"generator.checkpoint={ckpt}",
         "-p", f"retarget.checkpoint={ckpt}", "-p", "generator.max_length=16"],
        env,
    )  # fmt: skip
    watch = JointStateWatch()
    probe = GraphProbe()
    try:
        ready = launch.wait_ready(probe, "generator", "retarget")
        n_sched = launch.log.count("frames scheduled")
        subprocess.run(
            [sys.executable, str(SAY), "--discovery-timeout", "60", "hello my good friend"],
            env=env, capture_output=True, text=True, timeout=120, check=True,
        )  # fmt: skip
        t_end = time.monotonic() + 60
        while launch.log.count("frames scheduled") == n_sched:  # the sentence is being signed
            assert time.monotonic() < t_end, launch.log[-4000:]
            time.sleep(0.02)
        time.sleep(0.3)
        [pid] = launch.pids("retarget")
        os.kill(pid, signal.SIGKILL)
        t_kill = time.monotonic()
        launch.wait_for(r"\[retarget\] started \(pid \d+, start #2\)", 30)
        time.sleep(max(0.0, t_kill + settle + 1.0 - time.monotonic()))
        _, _, dq_end, names = watch.window(t_kill + settle, t_kill + settle + 1.0)
        stamps, q_all, _, _ = watch.window(t_kill, t_kill + settle + 1.0)
        assert np.isfinite(q_all).all()
        # safe stop: no joint races (damped), nothing jumps between samples. The rate is over
        # the stamps, at least one publish period (10 ms) apart, so samples a starved watcher
        # lost are not a jump: 10 rad/s = 0.1 rad between two samples at 100 Hz.
        dt = np.maximum(np.diff(stamps), 0.01)
        rate = np.abs(np.diff(q_all, axis=0)) / dt[:, None]
        i, j = np.unravel_index(rate.argmax(), rate.shape)
        assert rate[i, j] < 10.0, (
            f"{names[j]} jumped after the kill: {rate[i, j]:.1f} rad/s "
            f"({q_all[i + 1, j] - q_all[i, j]:+.3f} rad in {stamps[i + 1] - stamps[i]:.3f} s, "
            f"{len(stamps)} samples in {stamps[-1] - stamps[0]:.2f} s)"
        )
        arm = [i for i, n in enumerate(names) if "shoulder" in n or "elbow" in n]
        assert np.abs(dq_end[:, arm]).max() < 0.3, f"the arms still move {settle} s after the kill"
        # the respawned node subscribes (and is matched), then the next sentence is signed
        wait_until_retarget_ready(launch, probe, ready["retarget"], 2)
        done = say("thank you", env)
        assert done.returncode == 0, done.stdout + done.stderr + launch.log[-4000:]
    finally:
        probe.close()
        watch.close()
        launch.stop()
