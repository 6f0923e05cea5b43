"""Record RoBoSTAR topics to a rosbag2 bag (MCAP by default) until SIGINT/SIGTERM.

Example::

    robostar record --out outputs/bags/run1
    robostar record --out run2 --storage sqlite3 \
        --topics /robostar/text /joint_states
    robostar record --out run3 --max-bag-duration 600
    robostar record --recover outputs/bags/run1   # after a crash

Every publisher of a recorded topic is heard, whatever QoS it offers (the subscriptions follow
the publishers, as rosbag2's do). The bag is one file unless ``--max-bag-duration`` /
``--max-bag-size`` split it, and is closed cleanly on Ctrl-C or SIGTERM. A recorder killed by
SIGKILL, the OOM killer or a power cut loses at most ``--flush-seconds`` (0.1 s): the pending
messages go to disk as a complete MCAP chunk that often; ``--recover BAG`` (or the next read)
turns what it left into a complete bag that rosbags, ``ros2 bag`` and MCAP readers open.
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
from robostar_core.bag import BagError, BagRecorder, recover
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
        "--max-bag-duration",
        type=float,
        default=None,
        metavar="S",
        help="start a new bag file after S seconds (default: one file)",
    )
    ap.add_argument(
        "--max-bag-size",
        type=int,
        default=None,
        metavar="BYTES",
        help="start a new bag file once the current one is this large (default: no limit)",
    )
    ap.add_argument(
        "--flush-seconds",
        type=float,
        default=0.1,
        help="write pending messages as a complete chunk and sync at least this often: the "
        "most a crash loses [s] (default 0.1)",
    )
    ap.add_argument(
        "--recover",
        type=Path,
        default=None,
        metavar="BAG",
        help="finish the bag a killed recorder left (salvage its open file, rebuild "
        "metadata.yaml), print what it holds, and exit",
    )
    ap.add_argument(
        "--duration",
        type=float,
        default=None,
        help="stop after this many seconds (default: until a signal)",
    )
    args = ap.parse_args(argv)
    if args.recover is not None:
        try:
            info = recover(args.recover)
        except BagError as e:
            print(f"record: {e}", file=sys.stderr)
            return 2
        print(
            f"record: {args.recover}: {info['message_count']} messages in "
            f"{len(info['relative_file_paths'])} file(s); salvaged {info['recovered']}",
            flush=True,
        )
        return 0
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
            node,
            out,
            args.topics,
            storage=args.storage,
            max_bag_duration_s=args.max_bag_duration,
            max_bag_size_bytes=args.max_bag_size,
            flush_seconds=args.flush_seconds,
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
