"""Every robostar_msgs type and sensor_msgs/JointState crosses real DDS between two processes."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402

from tests.foundation import samples  # noqa: E402

PEER = Path(__file__).with_name("echo_peer.py")


def test_every_message_type_round_trips_between_processes(ros_env: dict[str, str]) -> None:
    peer = subprocess.Popen(
        [sys.executable, str(PEER), "--timeout", "40"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rclpy.init()
    node = Node("roundtrip_test")
    try:
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        sent = {name: make() for name, make in samples.ALL.items()}
        received: dict[str, object] = {}
        pubs = {n: node.create_publisher(type(m), f"/rt_in/{n}", qos) for n, m in sent.items()}
        subs = [
            node.create_subscription(
                type(m), f"/rt_out/{n}", lambda msg, n=n: received.setdefault(n, msg), qos
            )
            for n, m in sent.items()
        ]
        assert len(subs) == len(sent)
        deadline = time.monotonic() + 35.0
        while time.monotonic() < deadline and len(received) < len(sent):
            for n, msg in sent.items():
                if n not in received and pubs[n].get_subscription_count() > 0:
                    pubs[n].publish(msg)
            rclpy.spin_once(node, timeout_sec=0.2)
        assert set(received) == set(sent), f"missing echoes: {set(sent) - set(received)}"
        for n, msg in sent.items():
            assert received[n] == msg, f"{n} changed on the way: {received[n]} != {msg}"
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        peer.wait(timeout=20)
    assert peer.returncode == 0, peer.stdout.read() if peer.stdout else ""
