"""The whole graph as a subprocess for the benchmarks that drive it (bench_soak, bench_pace).

:class:`LaunchedGraph` starts ``scripts/launch.py`` on a private ``ROS_DOMAIN_ID`` with
localhost-only discovery (also set in this process, so its own rclpy node joins the same
graph), collects the launcher's merged log, and stops every node with SIGINT (then SIGKILL)
on :meth:`stop`.
"""

from __future__ import annotations

import json
import os
import random
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


class LaunchedGraph:
    """``launch.py`` with ``launch_args`` (e.g. ``["--input", "speech"]``) and ``-p`` overrides."""

    def __init__(self, launch_args: list[str], params: list[str]) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        env.setdefault("ROS_DOMAIN_ID", str(random.randint(100, 199)))
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
        overrides = [a for p in params for a in ("-p", p)]
        launcher = str(ROOT / "scripts" / "launch.py")
        cmd = [sys.executable, launcher, "--domain-id", env["ROS_DOMAIN_ID"], *launch_args]
        cmd += overrides
        self.process = subprocess.Popen(
            cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1
        )
        self.lines: list[str] = []
        threading.Thread(
            target=lambda: self.lines.extend(iter(self.process.stdout.readline, "")), daemon=True
        ).start()

    @property
    def log(self) -> str:
        return "".join(self.lines)

    def alive(self) -> bool:
        return self.process.poll() is None

    def pids(self, nodes: tuple[str, ...]) -> dict[str, list[int]]:
        """Every pid each node was started with (respawns included), from the launcher's log."""
        text = self.log
        return {
            k: [int(p) for p in re.findall(rf"\[{k}\] started \(pid (\d+)", text)] for k in nodes
        }

    def crashes(self) -> int:
        return self.log.count("exited with code")

    def respawns(self) -> int:
        return len(re.findall(r"start #[2-9]", self.log))

    def stop(self, timeout: float = 30.0) -> None:
        self.process.send_signal(signal.SIGINT)
        try:
            self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()


def write_outputs(out: dict, log: str, json_path: Path | None, log_path: Path | None) -> None:
    """The result as JSON and the graph's log, where the command line asked for them."""
    if log_path:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        log_path.write_text(log)
    if json_path:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(out, indent=1))


class BackgroundSpin:
    """Spins an rclpy node in a daemon thread until :meth:`stop` (callbacks run there)."""

    def __init__(self, node, period_s: float = 0.05) -> None:
        import rclpy

        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=lambda: [
                rclpy.spin_once(node, timeout_sec=period_s) for _ in iter(self._stop.is_set, True)
            ],
            daemon=True,
        )
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        self._thread.join(timeout=timeout)


def add_graph_arguments(ap) -> None:
    """The options every graph bench takes: launch overrides and where its outputs go."""
    ap.add_argument("-p", "--param", action="append", default=[], help="launch.py -p override")
    ap.add_argument("--json", type=Path, help="also write the result here")
    ap.add_argument("--log", type=Path, help="write the whole graph log here")
