"""Publish a recorded bag's topics back with their original timing.

Example::

    robostar replay outputs/bags/run1 --topics /robostar/text --rate 1.0

Replaying /robostar/text into a running graph re-performs the recorded sentences; replaying
/robostar/joint_reference drives the controller with the recorded references.
"""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

import rclpy
from rclpy.node import Node

from robostar_core.bag import BagError, BagPlayer


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bag", type=Path, help="bag directory")
    ap.add_argument("--topics", nargs="+", default=None, help="only these topics")
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed factor")
    args = ap.parse_args(argv)
    rclpy.init()
    node = Node("robostar_replay")
    stop = threading.Event()
    try:
        player = BagPlayer(node, args.bag, rate=args.rate, topics=args.topics)
        n = player.play(stop=stop)
        print(f"replay: published {n} messages from {args.bag}", flush=True)
        return 0
    except BagError as e:
        print(f"replay: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        stop.set()
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
