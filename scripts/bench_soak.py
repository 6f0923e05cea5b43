#!/usr/bin/env python3
"""Soak the running graph: many sentences, valid, invalid and overlong, some faster than they
can be signed; count what happened to each and watch every node's memory.

Starts the graph with scripts/launch.py, publishes ``--n`` sentences on /robostar/text (a
plain RELIABLE/VOLATILE publisher, as user code writes one), in bursts that overfill the
generator's queue, and follows /robostar/events and /robostar/joint_reference. Prints JSON:

- ``published``, ``accepted`` (QUEUED), ``signed`` (retarget FINISHED), ``rejected`` with the
  reason (generator FAILED / DROPPED, by detail), ``unaccounted`` (published sentences the
  generator gave no event at all: must be 0), ``failed_after_accept`` and, of those,
  ``failed_after_first_reference`` (sentences cut off after the robot began them: must be 0),
  ``pending_at_timeout`` (accepted, but neither signed nor failed when ``--timeout``, the
  whole run's budget, ran out: must be empty);
- ``crashes`` (node exits seen by the launcher) and ``respawns``: must be 0;
- ``text_to_first_reference_s``: p50 / p95 / max over signed sentences (queue waits included),
  and ``started_to_first_reference_s`` (generation start -> first reference, without them);
- ``rss_mib``: each node's resident memory after warm-up and at the end, and the growth;
- ``queue``: the most accepted sentences not yet signed at once, how many were dropped because
  the generator's queue was full.

Examples::

    .venv/bin/python scripts/bench_soak.py --n 200                   # the embedded default
    .venv/bin/python scripts/bench_soak.py --quick                   # 24 sentences
    .venv/bin/python scripts/bench_soak.py --n 50 -p generator.checkpoint=outputs/gen/best
"""

from __future__ import annotations

import argparse
import json
import random
import re
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from graph_harness import (  # noqa: E402
    BackgroundSpin,
    LaunchedGraph,
    add_graph_arguments,
    write_outputs,
)

from robostar_core import topics as T  # noqa: E402
from robostar_core.events import EventState  # noqa: E402

NODES = ("generator", "retarget", "sim")
VALID = [
    "Where is the library?",
    "My brother likes coffee.",
    "We go home tomorrow.",
    "Is your sister happy?",
    "Thank you very much.",
    "The dog sleeps in the house.",
    "I want water please.",
    "My friend Anna likes apples.",
]
INVALID = ["", "   ", "\x00\x01\x02", "\t\n\r"]
OVERLONG = " ".join(["the teacher reads a long book"] * 400)  # ~12,000 characters


def sentences(n: int, seed: int) -> list[tuple[str, str]]:
    """``(kind, text)``: ~70 % valid, ~20 % invalid, ~10 % overlong, shuffled."""
    rng = random.Random(seed)
    out = []
    for i in range(n):
        r = rng.random()
        if r < 0.2:
            out.append(("invalid", rng.choice(INVALID)))
        elif r < 0.3:
            out.append(("overlong", f"{OVERLONG} {i}"))
        else:
            out.append(("valid", f"{rng.choice(VALID)[:-1]} number {i}."))
    return out


def rss_mib(pid: int) -> float:
    """Resident set size of a process [MiB] (0 if it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except FileNotFoundError:
        pass
    return 0.0


class Tracker:
    """Follows events and references (callbacks run in the spinning thread)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.queued: dict[str, tuple[str, float]] = {}  # uid -> (text, time)
        self.first_ref: dict[str, float] = {}
        self.started: dict[str, float] = {}
        self.finished: set[str] = set()
        self.failed_after: dict[str, str] = {}
        self.rejected: list[tuple[str, str]] = []  # (text, reason)
        self.received: set[str] = set()  # generator ids: one per sentence it was given
        self.seen: dict[str, list[str]] = {}  # uid -> "stage STATE" of each event, in order

    def on_event(self, ev) -> None:
        with self.lock:
            seen = self.seen.setdefault(ev.utterance_id, [])
            seen.append(f"{ev.stage} {EventState(ev.state).name}")
            if ev.stage == "generator" and ev.state == 0:
                self.queued[ev.utterance_id] = (ev.text, time.monotonic())
                self.received.add(ev.utterance_id)
            elif (
                ev.stage == "generator"
                and ev.state in (3, 4)
                and ev.utterance_id not in self.queued
            ):
                reason = re.sub(r"\d+", "N", ev.detail)[:60]
                self.rejected.append((ev.text, reason))
                self.received.add(ev.utterance_id)
            elif ev.stage == "generator" and ev.state == 1:
                self.started[ev.utterance_id] = time.monotonic()
            elif ev.stage == "retarget" and ev.state == 2:
                self.finished.add(ev.utterance_id)
            elif ev.state in (3, 4) and ev.utterance_id in self.queued:
                reason = re.sub(r"\d+", "N", ev.detail)[:60]
                self.failed_after[ev.utterance_id] = f"{ev.stage}: {reason}"

    def on_reference(self, msg) -> None:
        uid = msg.header.frame_id
        with self.lock:
            self.first_ref.setdefault(uid, time.monotonic())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=200, help="sentences to publish")
    ap.add_argument("--quick", action="store_true", help="24 sentences (a smoke run)")
    ap.add_argument("--burst", type=int, default=12, help="sentences per burst (queue: 8)")
    ap.add_argument("--gap", type=float, default=1.0, help="[s] between sentences of no burst")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=3600.0, help="[s] for the whole run")
    add_graph_arguments(ap)
    args = ap.parse_args(argv)
    n = 24 if args.quick else args.n

    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from robostar_msgs.msg import PipelineEvent
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    graph = LaunchedGraph([], args.param)

    def pids() -> dict[str, list[int]]:
        return graph.pids(NODES)

    rclpy.init()
    node = Node("robostar_bench_soak")
    tracker = Tracker()
    node.create_subscription(PipelineEvent, T.EVENTS, tracker.on_event, T.qos_profile(T.EVENTS))
    node.create_subscription(JointState, T.JOINT_REFERENCE, tracker.on_reference,
                             T.qos_profile(T.JOINT_REFERENCE))  # fmt: skip
    pub = node.create_publisher(String, T.TEXT, QoSProfile(depth=50))  # RELIABLE + VOLATILE
    spinner = BackgroundSpin(node, 0.05)
    out: dict = {}
    t_start = time.monotonic()
    try:
        # the retarget node logs once its token subscription has matched the generator's
        # publisher (discovery done; the topic's TRANSIENT_LOCAL history covers the rest)
        t_end = time.monotonic() + 180
        while not ("loaded generator" in graph.log and "matched a token publisher" in graph.log):
            if time.monotonic() > t_end or not graph.alive():
                raise SystemExit("soak: the graph did not start:\n" + graph.log[-3000:])
            time.sleep(0.2)
        while pub.get_subscription_count() == 0:
            if time.monotonic() > t_end:
                raise SystemExit("soak: nobody subscribes to " + T.TEXT)
            time.sleep(0.05)
        time.sleep(1.0)
        plan = sentences(n, args.seed)
        published: list[tuple[str, str, float]] = []
        rss_warm: dict[str, float] = {}
        max_waiting = 0
        rng = random.Random(args.seed + 1)
        i = 0
        while i < len(plan):
            burst = args.burst if rng.random() < 0.15 else 1
            for kind, text in plan[i : i + burst]:
                pub.publish(String(data=text))
                published.append((kind, text, time.monotonic()))
            i += burst
            time.sleep(args.gap if burst == 1 else 3.0)
            with tracker.lock:
                done = len(tracker.finished) + len(tracker.failed_after)
                max_waiting = max(max_waiting, len(tracker.queued) - done)
            if not rss_warm and len(tracker.finished) >= 5:  # warmed up: models loaded, used
                rss_warm = {k: rss_mib(v[-1]) for k, v in pids().items() if v}
            if time.monotonic() - t_start > args.timeout:
                break
        # let the graph work through everything it accepted
        t_end = t_start + args.timeout  # the whole run's budget
        pending: set[str] = set()
        while True:
            with tracker.lock:
                pending = set(tracker.queued) - tracker.finished - set(tracker.failed_after)
            if not pending or time.monotonic() > t_end:
                break
            time.sleep(0.5)
        time.sleep(1.0)
        rss_end = {k: rss_mib(v[-1]) for k, v in pids().items() if v}
        if not rss_warm:
            rss_warm = rss_end
        with tracker.lock:
            signed = [u for u in tracker.queued if u in tracker.finished]
            latency = [tracker.first_ref[u] - tracker.queued[u][1] for u in signed
                       if u in tracker.first_ref]  # fmt: skip
            service = [tracker.first_ref[u] - tracker.started[u] for u in signed
                       if u in tracker.first_ref and u in tracker.started]  # fmt: skip
            # the generator gives every sentence it receives an id and a first event (QUEUED,
            # or FAILED / DROPPED with the reason), so ids seen == sentences it heard
            unaccounted = len(published) - len(tracker.received)
            rejected = Counter(r for _, r in tracker.rejected)
            out = {
                "published": len(published),
                "published_by_kind": dict(Counter(k for k, _, _ in published)),
                "accepted": len(tracker.queued),
                "signed": len(signed),
                "failed_after_accept": dict(Counter(tracker.failed_after.values())),
                # of those, how many the robot had started to perform (must be 0: a sentence
                # is scheduled whole or refused before its first reference)
                "failed_after_first_reference": sum(
                    u in tracker.first_ref for u in tracker.failed_after
                ),
                "rejected": dict(rejected),
                "unaccounted": unaccounted,
                # accepted, but neither finished nor failed when the run's time was up: the
                # events each one got (where it stopped)
                "pending_at_timeout": {u: tracker.seen.get(u, []) for u in sorted(pending)},
                "text_to_first_reference_s": {
                    "p50": float(np.percentile(latency, 50)) if latency else None,
                    "p95": float(np.percentile(latency, 95)) if latency else None,
                    "max": float(max(latency)) if latency else None,
                },
                "started_to_first_reference_s": {
                    "p50": float(np.percentile(service, 50)) if service else None,
                    "p95": float(np.percentile(service, 95)) if service else None,
                },
                "queue": {
                    "max_in_flight": max_waiting,
                    "dropped_full": sum(c for r, c in rejected.items() if "queue full" in r),
                },
            }
        out["crashes"], out["respawns"] = graph.crashes(), graph.respawns()
        out["rss_mib"] = {
            k: {"warm": round(rss_warm.get(k, 0.0), 1), "end": round(v, 1),
                "growth": round(v / rss_warm[k] - 1.0, 4) if rss_warm.get(k) else None}
            for k, v in rss_end.items()
        }  # fmt: skip
        out["seconds"] = round(time.monotonic() - t_start, 1)
    finally:
        spinner.stop()
        node.destroy_node()
        rclpy.try_shutdown()
        graph.stop()
    print(json.dumps(out, indent=1))
    if out.get("unaccounted") or out.get("pending_at_timeout"):
        with tracker.lock:
            print(f"soak: generator ids seen {sorted(tracker.received)}", file=sys.stderr)
        print(graph.log[-4000:], file=sys.stderr)
    write_outputs(out, graph.log, args.json, args.log)
    ok = (
        out.get("crashes") == 0
        and out.get("respawns") == 0
        and out.get("unaccounted") == 0
        and not out.get("pending_at_timeout")
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
