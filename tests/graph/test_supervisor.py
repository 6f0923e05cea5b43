"""Supervisor: prefixed logs, respawn of a crashed child, clean stop with no orphans."""

from __future__ import annotations

import io
import os
import sys
import time

from robostar.supervisor import ProcessSpec, Supervisor


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead for our purposes
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_respawn_prefix_and_stop() -> None:
    out = io.StringIO()
    crash = ProcessSpec(
        "crasher",
        [sys.executable, "-c", "print('boom'); raise SystemExit(3)"],
        respawn=True,
        max_respawns=2,
        respawn_delay=0.05,
    )
    # a child that ignores SIGINT and spawns a grandchild: stop() must still end both
    stubborn = ProcessSpec(
        "stubborn",
        [
            sys.executable,
            "-c",
            (
                "import signal, subprocess, sys, time\n"
                "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
                "g = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'])\n"
                "print('grandchild', g.pid, flush=True)\n"
                "time.sleep(60)\n"
            ),
        ],
        respawn=False,
    )
    sup = Supervisor([crash, stubborn], out=out)
    sup.start()
    # wait on what the supervisor reports, not on fixed sleeps: a loaded CI machine takes
    # seconds per Python start-up
    t_end = time.monotonic() + 60
    while (
        "grandchild" not in out.getvalue()
        or sup.starts("crasher") < 3
        or "not respawning" not in out.getvalue()
        or out.getvalue().count("[crasher] boom") < 3
    ):
        assert time.monotonic() < t_end, out.getvalue()
        time.sleep(0.05)
    pid = sup.pid("stubborn")
    grandchild = int(out.getvalue().split("grandchild ")[1].split()[0])
    t0 = time.monotonic()
    codes = sup.stop(grace=0.5)
    assert time.monotonic() - t0 < 5
    assert codes["stubborn"] is not None
    assert not alive(pid)
    # the grandchild got SIGKILL with its group; on a loaded machine it may take a moment to go
    t_end = time.monotonic() + 5
    while alive(grandchild) and time.monotonic() < t_end:
        time.sleep(0.02)
    assert not alive(grandchild)
    log = out.getvalue()
    assert log.count("[crasher] boom") == 3  # first start + 2 respawns, then it gives up
    assert "not respawning" in log
