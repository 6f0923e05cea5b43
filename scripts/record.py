#!/usr/bin/env python3
"""Record RoBoSTAR topics to a rosbag2 bag (MCAP by default) until SIGINT/SIGTERM.

Example::

    .venv/bin/python scripts/record.py --out outputs/bags/run1
    .venv/bin/python scripts/record.py --out run2 --storage sqlite3 \
        --topics /robostar/text /joint_states

The bag is closed cleanly on Ctrl-C or SIGTERM: every message received before the signal
is in it, and metadata.yaml is written, so rosbags and `ros2 bag` read it. The recording is
split into files of ``--split-seconds`` (1 s) and metadata.yaml is rewritten after each, so
a recorder killed by SIGKILL, the OOM killer or a power cut loses at most the last file.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from robostar_core import topics as T
from robostar_core.bag import BagError, BagRecorder
from robostar_core.rosmain import stop_on_signals


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="bag directory to create (default outputs/bags/robostar-<time>)",
    )
    ap.add_argument(
        "--topics",
        nargs="+",
        default=sorted(T.TOPICS),
        metavar="TOPIC",
        help="topics to record (default: every graph topic)",
    )
    ap.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    ap.add_argument(
        "--split-seconds",
        type=float,
        default=1.0,
        help="start a new bag file after this long: the most a crash loses [s] (default 1)",
    )
    ap.add_argument(
        "--duration",
        type=float,
        default=None,
        help="stop after this many seconds (default: until a signal)",
    )
    args = ap.parse_args(argv)
    out = args.out or Path("outputs/bags") / time.strftime("robostar-%Y%m%d-%H%M%S")
    out.parent.mkdir(parents=True, exist_ok=True)

    # Ctrl-C / SIGTERM only set a flag. rclpy's default handler raises KeyboardInterrupt
    # wherever the main thread is, which can be inside a write or a file rotation of the
    # recorder, leaving a half-closed file that the final close then trips over.
    stop = stop_on_signals()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node("robostar_recorder")
    try:
        recorder = BagRecorder(
            node, out, args.topics, storage=args.storage, split_seconds=args.split_seconds
        )
    except BagError as e:
        print(f"record: {e}", file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
        return 2
    node.get_logger().info(f"recording {len(args.topics)} topics to {out} ({args.storage})")
    t_end = None if args.duration is None else time.monotonic() + args.duration
    try:
        while not stop.is_set() and rclpy.ok() and (t_end is None or time.monotonic() < t_end):
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        stats = recorder.close()
        print(f"record: wrote {stats.total} messages to {out}: {stats.counts}", flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
