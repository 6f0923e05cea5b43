#!/usr/bin/env python3
"""Publish a sentence on /robostar/text, optionally waiting until the robot has signed it.

Examples::

    .venv/bin/python scripts/say.py "Where is the library?"
    .venv/bin/python scripts/say.py --wait --timeout 120 "Nice to meet you."

With --wait the command returns when the retarget node has streamed the last joint
reference of this sentence and /joint_states shows the robot settled (every joint slower
than --settle-velocity for --settle-time). Exit status: 0 done, 1 failed or dropped by a
stage (its reason is printed), 2 timed out.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node
from robostar_msgs.msg import PipelineEvent
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from robostar_generator import topics as T


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("text", help="the sentence to sign")
    ap.add_argument("--wait", action="store_true", help="wait until the robot has signed it")
    ap.add_argument("--timeout", type=float, default=180.0, help="[s] for --wait")
    ap.add_argument(
        "--discovery-timeout",
        type=float,
        default=15.0,
        help="[s] to wait for a subscriber of /robostar/text",
    )
    ap.add_argument("--settle-velocity", type=float, default=0.05, help="[rad/s]")
    ap.add_argument("--settle-time", type=float, default=0.5, help="[s]")
    ap.add_argument("--json", action="store_true", help="print the events as JSON lines")
    args = ap.parse_args(argv)
    if not args.text.strip():
        print("say: the sentence is empty", file=sys.stderr)
        return 1

    rclpy.init()
    node = Node("robostar_say")
    events: list[PipelineEvent] = []
    state = {"last_moving": time.monotonic(), "moved": False}

    def on_event(ev: PipelineEvent) -> None:
        if ev.text == args.text or (events and ev.utterance_id == events[-1].utterance_id):
            events.append(ev)
            if args.json:
                print(
                    json.dumps(
                        {
                            "stage": ev.stage,
                            "state": ev.state,
                            "id": ev.utterance_id,
                            "detail": ev.detail,
                        }
                    ),
                    flush=True,
                )

    def on_joints(js: JointState) -> None:
        v = np.abs(np.asarray(js.velocity)) if len(js.velocity) else np.zeros(1)
        if v.size and float(v.max()) > args.settle_velocity:
            state["last_moving"] = time.monotonic()
            state["moved"] = True

    pub = node.create_publisher(String, T.TEXT, T.qos_profile(T.TEXT))
    if args.wait:
        node.create_subscription(PipelineEvent, T.EVENTS, on_event, T.qos_profile(T.EVENTS))
        node.create_subscription(
            JointState, T.JOINT_STATES, on_joints, T.qos_profile(T.JOINT_STATES)
        )
    try:
        t_disc = time.monotonic() + args.discovery_timeout
        while pub.get_subscription_count() == 0 and time.monotonic() < t_disc:
            rclpy.spin_once(node, timeout_sec=0.05)
        if pub.get_subscription_count() == 0:
            print(
                "say: nobody subscribes to /robostar/text (is the graph running?)", file=sys.stderr
            )
            return 2
        time.sleep(0.2)  # let the matched subscription settle before publishing
        pub.publish(String(data=args.text))
        print(f"say: published {args.text!r}", flush=True)
        if not args.wait:
            time.sleep(0.3)
            return 0
        t_end = time.monotonic() + args.timeout
        streamed = False
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
            for ev in events:
                if ev.state in (PipelineEvent.FAILED, PipelineEvent.DROPPED):
                    print(
                        f"say: {ev.stage} {'failed' if ev.state == 3 else 'dropped'} the "
                        f"sentence: {ev.detail}",
                        file=sys.stderr,
                    )
                    return 1
                if ev.stage == "retarget" and ev.state == PipelineEvent.FINISHED:
                    streamed = True
            settled = time.monotonic() - state["last_moving"] > args.settle_time
            if streamed and settled:
                print("say: done", flush=True)
                return 0
        print("say: timed out", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
