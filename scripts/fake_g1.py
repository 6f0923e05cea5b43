#!/usr/bin/env python3
"""Loopback fake G1: the MuJoCo simulator behind the robot's low-level DDS protocol.

Subscribes `rt/lowcmd` and `rt/arm_sdk`, ignores commands with a wrong CRC or `mode_machine` (as
the robot does), applies the motor drivers' PD law, and publishes `rt/lowstate` at 500 Hz.

Example (terminal 1, then run the bridge node on the same domain / interface):

    .venv/bin/python scripts/fake_g1.py --domain 150 --interface lo
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from robostar_sim.dds import DdsParticipant
from robostar_sim.fake_robot import FakeG1, FakeG1Config
from robostar_sim.model import default_model_path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", type=int, default=0, help="DDS domain id (robot: 0)")
    parser.add_argument(
        "--interface", default="lo", help="network interface to bind (default: lo, loopback)"
    )
    parser.add_argument("--model", default=None, help="robot MJCF (default: the project robot)")
    parser.add_argument(
        "--mode-machine", type=int, default=5, help="robot type code reported and required"
    )
    parser.add_argument("--duration", type=float, default=None, help="stop after this many s")
    parser.add_argument(
        "--state-every", type=int, default=1, help="publish rt/lowstate every N physics steps"
    )
    args = parser.parse_args(argv)

    fake = FakeG1(
        args.model or default_model_path(), config=FakeG1Config(mode_machine=args.mode_machine)
    )
    participant = DdsParticipant(args.domain, network_interface=args.interface)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    print(
        f"fake G1 on domain {args.domain} ({args.interface}), mode_machine {args.mode_machine}",
        flush=True,
    )
    fake.serve(participant, duration_s=args.duration, stop=stop, state_every=args.state_every)
    print(
        f"accepted {fake.accepted}, rejected crc {fake.rejected_crc}, "
        f"rejected mode_machine {fake.rejected_mode_machine}",
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
