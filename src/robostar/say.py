"""Publish a sentence on /robostar/text, optionally waiting until the robot has signed it.

Examples::

    robostar say "Where is the library?"
    robostar say --wait --timeout 120 "Nice to meet you."

The command waits until the generator subscribes to /robostar/text, publishes, and stays
until every subscriber has acknowledged the sentence (the topic is TRANSIENT_LOCAL, so a
subscriber whose side of the discovery is still catching up fetches it then).

With --wait it first waits until its /robostar/events subscription has matched the retarget
node's publisher (events are VOLATILE: a just-started or just-respawned peer can take seconds
to discover), then returns when the retarget node has streamed the last joint reference of
this sentence and /joint_states shows the robot settled (every joint slower than
--settle-velocity for --settle-time). Exit status: 0 done, 1 failed or dropped by a stage
(its reason is printed), 2 timed out or nobody listening.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from robostar_msgs.msg import PipelineEvent
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from robostar_core import topics as T
from robostar_core.rosmain import wait_for_publisher, wait_for_subscriber


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("text", help="the sentence to sign")
    ap.add_argument("--wait", action="store_true", help="wait until the robot has signed it")
    ap.add_argument("--timeout", type=float, default=180.0, help="[s] for --wait")
    ap.add_argument(
        "--discovery-timeout",
        type=float,
        default=15.0,
        help="[s] to wait for the generator to subscribe to /robostar/text",
    )
    ap.add_argument(
        "--subscriber-node",
        default="robostar_generator",
        help="node whose subscription to wait for ('' = any subscriber)",
    )
    ap.add_argument(
        "--events-node",
        default="robostar_retarget",
        help="with --wait: node whose /robostar/events publisher to match before publishing"
        " (its events are not kept for late subscribers)",
    )
    ap.add_argument(
        "--ack-timeout",
        type=float,
        default=10.0,
        help="[s] to wait for the subscribers to acknowledge the sentence",
    )
    ap.add_argument("--settle-velocity", type=float, default=0.05, help="[rad/s]")
    ap.add_argument("--settle-time", type=float, default=0.5, help="[s]")
    ap.add_argument("--json", action="store_true", help="print the events as JSON lines")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if not args.text.strip():
        print("say: the sentence is empty", file=sys.stderr)
        return 1
    text = " ".join(args.text.split())  # as the generator normalises it

    rclpy.init()
    node = Node("robostar_say")
    events: list[PipelineEvent] = []
    state = {"last_moving": time.monotonic()}

    def on_event(ev: PipelineEvent) -> None:
        mine = ev.text == text or any(ev.utterance_id == e.utterance_id for e in events)
        if mine and ev.utterance_id:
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

    pub = node.create_publisher(String, T.TEXT, T.qos_profile(T.TEXT))
    events_sub = None
    if args.wait:
        events_sub = node.create_subscription(
            PipelineEvent, T.EVENTS, on_event, T.qos_profile(T.EVENTS)
        )
        node.create_subscription(
            JointState, T.JOINT_STATES, on_joints, T.qos_profile(T.JOINT_STATES)
        )

    try:
        # other subscribers (a recorder) do not count: wait for the generator itself
        if not wait_for_subscriber(
            node,
            pub,
            T.TEXT,
            node_name=args.subscriber_node or None,
            timeout=args.discovery_timeout,
        ):
            who = args.subscriber_node or "anybody"
            print(
                f"say: {who} does not subscribe to /robostar/text (is the graph running?)",
                file=sys.stderr,
            )
            return 2
        if events_sub is not None and not wait_for_publisher(
            node, events_sub, T.EVENTS, node_name=args.events_node, timeout=args.discovery_timeout
        ):
            print(
                f"say: {args.events_node}'s /robostar/events not matched after"
                f" {args.discovery_timeout:.0f} s; publishing anyway (its events may be missed)",
                file=sys.stderr,
            )
        pub.publish(String(data=text))
        acked = pub.wait_for_all_acked(Duration(nanoseconds=int(args.ack_timeout * 1e9)))
        note = "" if acked else " (not acknowledged by every subscriber)"
        print(f"say: published {text!r}{note}", flush=True)
        if not args.wait:
            return 0 if acked else 2
        t_end = time.monotonic() + args.timeout
        streamed = False
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
            for ev in events:
                if ev.state in (PipelineEvent.FAILED, PipelineEvent.DROPPED):
                    what = "failed" if ev.state == PipelineEvent.FAILED else "dropped"
                    print(f"say: {ev.stage} {what} the sentence: {ev.detail}", file=sys.stderr)
                    return 1
                if ev.stage == "retarget" and ev.state == PipelineEvent.FINISHED:
                    streamed = True
            if streamed and time.monotonic() - state["last_moving"] > args.settle_time:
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
