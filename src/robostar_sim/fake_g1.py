"""Loopback fake G1: the MuJoCo simulator behind the robot's low-level DDS protocol.

Subscribes `rt/lowcmd` and `rt/arm_sdk`, ignores commands with a wrong CRC or `mode_machine` (as
the robot does), applies the motor drivers' PD law, and publishes `rt/lowstate` at 500 Hz.

Example (terminal 1, then run the bridge node on the same domain / interface):

    python -m robostar_sim.fake_g1 --domain 150 --interface lo
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from robostar_sim.dds import DdsParticipant, dds_version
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
        "--motion-mode", default="", help="high-level motion mode running at start (e.g. ai)"
    )
    parser.add_argument(
        "--stuck-mode", action="store_true", help="ReleaseMode fails: the motion mode stays"
    )
    parser.add_argument(
        "--fault-after", type=float, metavar="S", help="inject a motor fault after S seconds"
    )
    parser.add_argument("--fault-joint", default="left_elbow_joint", help="joint of the fault")
    parser.add_argument(
        "--fault-code",
        type=lambda v: int(v, 0),
        default=0x10,
        help="MotorState_.motorstate error code (default 0x10, chip overheating)",
    )
    parser.add_argument("--fault-temperature", type=int, default=40, help="its temperature [C]")
    parser.add_argument(
        "--state-every", type=int, default=1, help="publish rt/lowstate every N physics steps"
    )
    args = parser.parse_args(argv)

    fake = FakeG1(
        args.model or default_model_path(),
        config=FakeG1Config(
            mode_machine=args.mode_machine,
            motion_mode=args.motion_mode,
            motion_releasable=not args.stuck_mode,
        ),
    )
    if args.fault_after is not None:
        timer = threading.Timer(
            args.fault_after,
            fake.inject_fault,
            args=(args.fault_joint,),
            kwargs={"motorstate": args.fault_code,
                    "temperature": (args.fault_temperature, args.fault_temperature)},
        )  # fmt: skip
        timer.daemon = True
        timer.start()
    participant = DdsParticipant(args.domain, network_interface=args.interface)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    print(
        f"fake G1 on domain {args.domain} ({args.interface}), mode_machine {args.mode_machine}; "
        f"{dds_version()}",
        flush=True,
    )
    with participant:
        fake.serve(participant, duration_s=args.duration, stop=stop, state_every=args.state_every)
    print(
        f"accepted {fake.accepted}, rejected crc {fake.rejected_crc}, "
        f"rejected mode_machine {fake.rejected_mode_machine}, "
        f"rejected while a motion mode ran {fake.rejected_mode_active}, "
        f"motion mode at exit {fake.active_motion_mode!r}",
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
