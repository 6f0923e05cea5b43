"""A separate OS process for the DDS round-trip test: echoes /rt_in/<Type> to /rt_out/<Type>.

Run as ``python tests/foundation/echo_peer.py``; exits after ``--timeout`` seconds or after
echoing ``--count`` messages per type.
"""

from __future__ import annotations

import argparse
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from robostar_msgs.msg import AudioChunk, MotionClip, PipelineEvent, SignTokens
from sensor_msgs.msg import JointState

TYPES = {
    "SignTokens": SignTokens,
    "MotionClip": MotionClip,
    "AudioChunk": AudioChunk,
    "PipelineEvent": PipelineEvent,
    "JointState": JointState,
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--count", type=int, default=1)
    args = ap.parse_args()
    rclpy.init()
    node = Node("echo_peer")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    echoed = dict.fromkeys(TYPES, 0)
    pubs = {name: node.create_publisher(t, f"/rt_out/{name}", qos) for name, t in TYPES.items()}

    def make_cb(name: str):
        def cb(msg) -> None:
            pubs[name].publish(msg)
            echoed[name] += 1

        return cb

    subs = [node.create_subscription(t, f"/rt_in/{n}", make_cb(n), qos) for n, t in TYPES.items()]
    assert subs
    t_end = time.monotonic() + args.timeout
    while time.monotonic() < t_end and min(echoed.values()) < args.count:
        rclpy.spin_once(node, timeout_sec=0.05)
    # give the last echoes time to leave before tearing the participant down
    t_flush = time.monotonic() + 1.0
    while time.monotonic() < t_flush:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
