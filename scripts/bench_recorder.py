#!/usr/bin/env python3
"""How much a SIGKILLed recorder loses: JSON on stdout.

Each trial starts ``robostar record --topics /robostar/text`` as a child process, publishes
``--messages`` sentences from a plain rclpy publisher (default QoS: RELIABLE, VOLATILE) every
``--period`` seconds, kills the recorder with SIGKILL either ``--after`` seconds after the last
message ("after") or right after message ``--kill-at`` ("mid"), recovers the bag
(``robostar_core.bag.recover``) and counts what it holds.

    .venv/bin/python scripts/bench_recorder.py --trials 3
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def trial(mode: str, args: argparse.Namespace, domain: int, workdir: Path, k: int) -> dict:
    """One recording, killed, on a DDS domain of its own (discovery keeps a killed recorder's
    participant until its lease runs out, which would disturb the next trial's matching)."""
    import rclpy
    from rclpy.node import Node
    from std_msgs.msg import String

    from robostar_core.bag import read_bag, recover

    bag = workdir / f"{mode}-{k}"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    rec = subprocess.Popen(
        [sys.executable, "-m", "robostar.record", "--out", str(bag), "--topics", "/robostar/text"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = Node("bench_recorder_publisher", context=context)
    try:
        pub = node.create_publisher(String, "/robostar/text", 10)
        t_end = time.monotonic() + 60
        while pub.get_subscription_count() < 1:
            if time.monotonic() > t_end:
                raise SystemExit("bench_recorder: the recorder never subscribed")
            time.sleep(0.05)  # the match count needs no spinning
        time.sleep(0.5)  # the recorder's side of the match
        sent: list[float] = []
        for i in range(args.messages):
            pub.publish(String(data=f"s{i}"))
            sent.append(time.monotonic())
            time.sleep(args.period)
            if mode == "mid" and i + 1 == args.kill_at:
                break
        if mode == "after":
            time.sleep(args.after)
        os.kill(rec.pid, signal.SIGKILL)
        t_kill = time.monotonic()
        rec.wait(timeout=10)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    recover(bag)
    kept = [m.message.data for m in read_bag(bag)]
    lost_window = t_kill - sent[len(kept)] if len(kept) < len(sent) else 0.0
    return {
        "mode": mode,
        "sent": len(sent),
        "kept": len(kept),
        "prefix": kept == [f"s{i}" for i in range(len(kept))],
        "lost_window_s": round(lost_window, 4),
        "files": len(list(bag.glob("*.mcap"))),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=3, help="trials per mode")
    ap.add_argument("--messages", type=int, default=500)
    ap.add_argument("--period", type=float, default=0.004, help="[s] between messages")
    ap.add_argument("--after", type=float, default=0.1, help="[s] kill delay in mode 'after'")
    ap.add_argument("--kill-at", type=int, default=300, help="kill after this message ('mid')")
    args = ap.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    base = random.randint(100, 160)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for m, mode in enumerate(("after", "mid")):
            for k in range(args.trials):
                domain = base + m * args.trials + k
                results.append(trial(mode, args, domain, Path(tmp), k))
    print(json.dumps({"settings": vars(args), "trials": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
