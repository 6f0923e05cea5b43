#!/usr/bin/env python3
"""The robot side of the vendor-SDK test, written with Unitree's own Python SDK only.

Nothing here imports the project: the types, the channels, the CRC and the RPC server are
``unitree_sdk2py``'s (PyPI ``unitree_sdk2`` 1.0.1, on Cyclone DDS 0.10.2 as it pins), so the
bridge is checked against code that does not share its assumptions. As the robot does, it

* publishes ``rt/lowstate`` (``unitree_hg`` ``LowState_``) with its ``mode_machine`` and the CRC
  of the SDK's ``CRC`` class; motor positions follow the commanded ones with a first-order lag
  (enough for the bridge to see motion; no physics);
* subscribes ``rt/lowcmd`` and ``rt/arm_sdk`` and records every command it receives;
* serves the motion switcher (``motion_switcher``: CheckMode 1001 reports ``--motion-mode``,
  ReleaseMode 1003 releases it) with the SDK's RPC ``Server``.

At the end it checks every received command's CRC with the SDK's CRC and writes a JSON report.

Two workarounds for the PyPI wheel 1.0.1, which ships without two files of its source tree:
``unitree_sdk2py/__init__.py`` imports a ``b2`` package the wheel lacks (an empty module stands
in; nothing here uses it), and ``utils/crc.py`` loads ``lib/crc_amd64.so`` on Linux, which the
wheel lacks too: the SDK's own pure-Python CRC path (``CRC._crc_py``, the one it uses off Linux)
is selected instead. It is slow (~2 ms per ``LowCmd_``), so states go out at ``--state-hz`` and
the received commands are checked after the run.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import threading
import time
import types
from pathlib import Path
from unittest import mock

sys.modules.setdefault("unitree_sdk2py.b2", types.ModuleType("unitree_sdk2py.b2"))

from unitree_sdk2py.core.channel import (  # noqa: E402
    ChannelFactoryInitialize,
    ChannelPublisher,
    ChannelSubscriber,
)
from unitree_sdk2py.idl.default import unitree_hg_msg_dds__LowState_  # noqa: E402
from unitree_sdk2py.idl.unitree_hg.msg.dds_ import LowCmd_, LowState_  # noqa: E402
from unitree_sdk2py.rpc.server import Server  # noqa: E402
from unitree_sdk2py.utils.crc import CRC  # noqa: E402

API_CHECK_MODE, API_RELEASE_MODE = 1001, 1003  # unitree_sdk2 motion_switcher_api.hpp
N_BODY = 29  # G1 motors 0-28; slot 29's q is the arm_sdk blend weight


def sdk_crc() -> CRC:
    """The SDK's CRC class on its pure-Python path (the wheel lacks lib/crc_amd64.so)."""
    with mock.patch.object(platform, "system", return_value="Darwin"):
        return CRC()


class MotionSwitcher(Server):
    """The robot's motion switcher, on the SDK's RPC server."""

    def __init__(self, mode: str) -> None:
        super().__init__("motion_switcher")
        self.mode = mode
        self.calls: list[tuple[int, str]] = []

    def Init(self) -> None:  # noqa: N802 (the SDK's method name)
        self._SetApiVersion("1.0.0.1")
        self._RegistHandler(API_CHECK_MODE, self.check_mode, False)
        self._RegistHandler(API_RELEASE_MODE, self.release_mode, False)

    def check_mode(self, parameter: str) -> tuple[int, str]:
        self.calls.append((API_CHECK_MODE, self.mode))
        return 0, json.dumps({"form": "0", "name": self.mode})

    def release_mode(self, parameter: str) -> tuple[int, str]:
        self.calls.append((API_RELEASE_MODE, self.mode))
        self.mode = ""
        return 0, ""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--interface", default="lo")
    ap.add_argument("--mode-machine", type=int, default=5)
    ap.add_argument("--motion-mode", default="ai", help="mode CheckMode reports at start")
    ap.add_argument("--state-hz", type=float, default=100.0)
    ap.add_argument("--duration", type=float, default=10.0, help="[s] at most")
    ap.add_argument("--stop-file", help="end as soon as this file exists (the test's signal)")
    ap.add_argument("--report", required=True, help="JSON report path")
    args = ap.parse_args(argv)

    ChannelFactoryInitialize(args.domain, args.interface)
    crc = sdk_crc()
    received: list[tuple[float, str, LowCmd_]] = []
    lock = threading.Lock()
    q = [0.0] * 35
    q_target = [0.0] * 35

    def on_command(topic: str):
        def handler(cmd: LowCmd_) -> None:
            with lock:
                received.append((time.monotonic(), topic, cmd))
                for k in range(N_BODY):
                    m = cmd.motor_cmd[k]
                    if m.mode == 1 and m.kp > 0:
                        q_target[k] = m.q

        return handler

    switcher = MotionSwitcher(args.motion_mode)
    switcher.Init()
    switcher.Start()
    subs = []
    for topic in ("rt/lowcmd", "rt/arm_sdk"):
        sub = ChannelSubscriber(topic, LowCmd_)
        sub.Init(on_command(topic), 10)
        subs.append(sub)
    pub = ChannelPublisher("rt/lowstate", LowState_)
    pub.Init()
    print(f"vendor robot on domain {args.domain} ({args.interface})", flush=True)

    period = 1.0 / args.state_hz
    t0 = time.monotonic()
    tick = 0
    stop = Path(args.stop_file) if args.stop_file else None
    while time.monotonic() - t0 < args.duration and not (stop is not None and stop.exists()):
        state = unitree_hg_msg_dds__LowState_()
        state.mode_machine = args.mode_machine
        state.tick = int((time.monotonic() - t0) * 1000)
        with lock:
            for k in range(N_BODY):
                q[k] += 0.2 * (q_target[k] - q[k])
                state.motor_state[k].q = q[k]
                state.motor_state[k].temperature = [40, 40]
        state.crc = crc.Crc(state)
        pub.Write(state)
        tick += 1
        time.sleep(max(0.0, t0 + tick * period - time.monotonic()))

    with lock:
        got = list(received)
    report = {
        "states_sent": tick,
        "motion_switcher_calls": switcher.calls,
        "commands": [
            {
                "t": t,
                "topic": topic,
                "crc_valid": crc.Crc(cmd) == cmd.crc,
                "mode_machine": cmd.mode_machine,
                "mode": [cmd.motor_cmd[k].mode for k in range(N_BODY)],
                "kp": [cmd.motor_cmd[k].kp for k in range(N_BODY)],
                "kd": [cmd.motor_cmd[k].kd for k in range(N_BODY)],
                "q": [cmd.motor_cmd[k].q for k in range(N_BODY)],
                "weight": cmd.motor_cmd[N_BODY].q,
            }
            for t, topic, cmd in got
        ],
    }
    with open(args.report, "w") as f:
        json.dump(report, f)
    print(f"vendor robot: {len(got)} commands received, {tick} states sent", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
