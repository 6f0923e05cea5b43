#!/usr/bin/env python3
"""Latency of the running graph: sentence published -> first reference -> first robot motion.

Starts the graph with scripts/launch.py (unless --attach), then for each of N sentences
publishes it on /robostar/text and measures

- ``t_reference``: until the first /robostar/joint_reference of that sentence arrives;
- ``t_motion``: until /joint_states first shows a joint more than --motion-threshold away
  from where it was when the sentence was published (the robot really moves);
- ``hops``: the same path cut at the nodes' own timestamps (ROS time, one host):
  ``to_generator`` (published -> the generator's QUEUED event), ``queue`` (-> its STARTED),
  ``first_chunk`` (-> the header stamp of the sentence's first SignTokens),
  ``tokens_transport`` (-> that message received here), ``to_scheduled`` (first chunk produced
  -> the retarget STARTED event: decoded, retargeted, scheduled), ``to_reference`` (-> the first
  reference received here: the scheduler's release and the timer tick), ``to_motion`` (-> the
  robot moves);

waits for the robot to finish the sentence, and prints p50/p95 as JSON, with ``stalls``: how
many sentences' motion had to wait for late frames (from the retarget FINISHED events) and
the longest wait. ``--publisher``: a
default rclpy publisher (RELIABLE, VOLATILE, what user code writes) or a TRANSIENT_LOCAL one
(what say.py uses).

Example::

    .venv/bin/python scripts/bench_graph.py --n 20 -p generator.checkpoint=outputs/gen/best
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from robostar_msgs.msg import PipelineEvent, SignTokens
from sensor_msgs.msg import JointState
from std_msgs.msg import String

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from robostar_core import topics as T  # noqa: E402

SENTENCES = [
    "Where is the library?",
    "My brother likes coffee.",
    "The teacher reads a book.",
    "We go home tomorrow.",
    "Is your sister happy?",
    "The dog sleeps in the house.",
    "I want water please.",
    "They play football on Sunday.",
    "Thank you very much.",
    "The car is red.",
]


def percentiles(x: list[float]) -> dict[str, float]:
    a = np.asarray(x, dtype=float)
    return {
        "p50": float(np.percentile(a, 50)),
        "p95": float(np.percentile(a, 95)),
        "mean": float(a.mean()),
        "n": int(a.size),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=20, help="sentences to time")
    ap.add_argument("--attach", action="store_true", help="use an already running graph")
    ap.add_argument("-p", "--param", action="append", default=[], help="launch.py -p override")
    ap.add_argument("--motion-threshold", type=float, default=0.01, help="[rad]")
    ap.add_argument("--timeout", type=float, default=120.0, help="[s] per sentence")
    ap.add_argument(
        "--publisher", choices=("default", "transient"), default="default",
        help="QoS of the text publisher: rclpy's default (VOLATILE) or TRANSIENT_LOCAL",
    )  # fmt: skip
    args = ap.parse_args(argv)

    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(random.randint(100, 199)))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    launch = None
    if not args.attach:
        cmd = [
            sys.executable,
            str(ROOT / "scripts" / "launch.py"),
            "--domain-id",
            env["ROS_DOMAIN_ID"],
            *[a for p in args.param for a in ("-p", p)],
        ]
        launch = subprocess.Popen(
            cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )

    rclpy.init()
    node = Node("robostar_bench_graph")
    state: dict = {
        "q": None,
        "ref_at": None,
        "move_at": None,
        "q0": None,
        "done": set(),
        "stalls": [],
    }
    hop: dict = {}  # this sentence's timestamps [s, ROS time]

    def ros_now() -> float:
        return node.get_clock().now().nanoseconds * 1e-9

    def stamp(msg) -> float:
        return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec

    def on_ref(msg: JointState) -> None:
        if state["ref_at"] is None and state["q0"] is not None:
            state["ref_at"] = time.monotonic()
            hop.setdefault("reference", ros_now())

    def on_tokens(msg: SignTokens) -> None:
        if msg.utterance_id == hop.get("uid") and "chunk" not in hop:
            hop["chunk"], hop["chunk_rx"] = stamp(msg), ros_now()

    def on_js(msg: JointState) -> None:
        q = np.asarray(msg.position)
        state["q"] = q
        q0 = state["q0"]
        moved = (
            q0 is not None
            and state["move_at"] is None
            and q.shape == q0.shape
            and np.abs(q - q0).max() > args.motion_threshold
        )
        if moved:
            state["move_at"] = time.monotonic()
            hop.setdefault("motion", ros_now())

    def on_event(ev: PipelineEvent) -> None:
        if ev.stage == "retarget" and ev.state in (PipelineEvent.FINISHED, PipelineEvent.FAILED):
            state["done"].add(ev.utterance_id)
            m = re.search(r"stalled ([\d.]+) s in (\d+) place", ev.detail)
            if ev.state == PipelineEvent.FINISHED:
                state["stalls"].append(float(m.group(1)) if m else 0.0)
        if ev.stage == "generator" and ev.state == PipelineEvent.QUEUED and "uid" not in hop:
            hop["uid"], hop["queued"] = ev.utterance_id, stamp(ev)
        elif ev.utterance_id == hop.get("uid") and ev.state == PipelineEvent.STARTED:
            hop.setdefault(f"{ev.stage}_started", stamp(ev))

    qos = (
        QoSProfile(depth=10)  # rclpy's default: RELIABLE, VOLATILE
        if args.publisher == "default"
        else QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    )
    pub = node.create_publisher(String, T.TEXT, qos)
    node.create_subscription(SignTokens, T.SIGN_TOKENS, on_tokens, T.qos_profile(T.SIGN_TOKENS))
    node.create_subscription(
        JointState, T.JOINT_REFERENCE, on_ref, T.qos_profile(T.JOINT_REFERENCE)
    )
    node.create_subscription(JointState, T.JOINT_STATES, on_js, T.qos_profile(T.JOINT_STATES))
    node.create_subscription(PipelineEvent, T.EVENTS, on_event, T.qos_profile(T.EVENTS))
    results: dict[str, list[float]] = {"t_reference": [], "t_motion": []}
    hops: dict[str, list[float]] = {}
    hop_spans = (  # (name, from, to)
        ("to_generator", "published", "queued"),
        ("queue", "queued", "generator_started"),
        ("first_chunk", "generator_started", "chunk"),
        ("tokens_transport", "chunk", "chunk_rx"),
        ("to_scheduled", "chunk", "retarget_started"),
        ("to_reference", "retarget_started", "reference"),
        ("to_motion", "reference", "motion"),
    )
    failures = 0
    try:
        t_end = time.monotonic() + 120
        while (
            pub.get_subscription_count() == 0 or state["q"] is None
        ) and time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.1)
        time.sleep(5.0)  # let every node finish loading its models
        for i in range(args.n):
            text = SENTENCES[i % len(SENTENCES)]
            n_done = len(state["done"])
            state.update(ref_at=None, move_at=None, q0=state["q"].copy())
            hop.clear()
            t0 = time.monotonic()
            hop["published"] = ros_now()
            pub.publish(String(data=text))
            t_lim = t0 + args.timeout
            while len(state["done"]) == n_done and time.monotonic() < t_lim:
                rclpy.spin_once(node, timeout_sec=0.01)
            settle = time.monotonic() + 2.0  # let the robot finish and settle
            while time.monotonic() < settle:
                rclpy.spin_once(node, timeout_sec=0.01)
            if state["ref_at"] is None or state["move_at"] is None:
                failures += 1
                continue
            results["t_reference"].append(state["ref_at"] - t0)
            results["t_motion"].append(state["move_at"] - t0)
            for name, a, b in hop_spans:
                if a in hop and b in hop:
                    hops.setdefault(name, []).append(hop[b] - hop[a])
            print(
                f"{i + 1}/{args.n} ref {results['t_reference'][-1]:.3f} s "
                f"motion {results['t_motion'][-1]:.3f} s",
                file=sys.stderr,
            )
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if launch is not None:
            launch.send_signal(signal.SIGINT)
            launch.wait(timeout=20)
    out = {k: percentiles(v) for k, v in results.items() if v}
    out["hops"] = {k: percentiles(v) for k, v in hops.items()}
    out["publisher"] = args.publisher
    out["failures"] = failures
    stalls = np.array(state["stalls"])
    out["stalls"] = {  # the motion waiting for late frames (FINISHED events' details)
        "sentences_stalled": int((stalls > 0).sum()),
        "sentences": len(stalls),
        "stall_s_max": float(stalls.max()) if len(stalls) else 0.0,
    }
    out["cpu"] = os.cpu_count()
    print(json.dumps(out, indent=1))
    return 0 if failures == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
