"""A small process supervisor for the node graph (what ``ros2 launch`` would do).

Each node runs as its own OS process in its own process group. The supervisor

- prefixes every line a child prints with ``[name]``;
- respawns a child that exits unexpectedly (``respawn=True``), with a back-off and a cap;
- on :meth:`stop` (the launcher calls it on SIGINT/SIGTERM) sends SIGINT to every child,
  then SIGTERM after ``grace`` seconds, then SIGKILL, so nothing outlives it;
- asks the kernel to SIGTERM each child if the supervisor itself dies (PR_SET_PDEATHSIG),
  so even a SIGKILLed launcher leaves no orphans.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TextIO

__all__ = ["ProcessSpec", "Supervisor"]

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    with contextlib.suppress(OSError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    os.setpgrp()


@dataclass
class ProcessSpec:
    """One supervised process.

    Attributes:
        name: log prefix and key.
        argv: command line.
        respawn: restart the process when it exits while the supervisor is running.
        max_respawns: give up after this many restarts.
        respawn_delay: [s] wait before a restart.
        env: extra environment variables (merged over the supervisor's environment).
    """

    name: str
    argv: Sequence[str]
    respawn: bool = True
    max_respawns: int = 5
    respawn_delay: float = 1.0
    env: dict[str, str] = field(default_factory=dict)


@dataclass
class _Child:
    spec: ProcessSpec
    proc: subprocess.Popen[str] | None = None
    starts: int = 0
    exit_codes: list[int] = field(default_factory=list)


class Supervisor:
    """Start, watch, respawn and stop a set of processes.

    Args:
        specs: the processes.
        env: base environment of every child (default: this process's).
        out: where prefixed log lines go (default stdout).
        on_exit: called as ``on_exit(name, returncode)`` whenever a child exits.
    """

    def __init__(
        self,
        specs: Sequence[ProcessSpec],
        *,
        env: dict[str, str] | None = None,
        out: TextIO | None = None,
        on_exit: Callable[[str, int], None] | None = None,
    ) -> None:
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise ValueError(f"process names must be unique, got {names}")
        self._children = {s.name: _Child(s) for s in specs}
        self._env = dict(os.environ if env is None else env)
        self._out = out or sys.stdout
        self._out_lock = threading.Lock()
        self._on_exit = on_exit
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []

    # -- public --------------------------------------------------------------------------
    def start(self) -> None:
        """Start every process and a watcher thread per process."""
        for child in self._children.values():
            self._spawn(child)
            t = threading.Thread(target=self._watch, args=(child,), daemon=True)
            t.start()
            self._threads.append(t)

    def pid(self, name: str) -> int | None:
        proc = self._children[name].proc
        return proc.pid if proc is not None and proc.poll() is None else None

    def starts(self, name: str) -> int:
        """How many times ``name`` was started (1 + respawns)."""
        return self._children[name].starts

    def running(self) -> dict[str, bool]:
        return {n: c.proc is not None and c.proc.poll() is None for n, c in self._children.items()}

    def wait(self, poll: float = 0.2) -> None:
        """Block until stop() is called or every process has ended for good."""
        while not self._stopping.is_set():
            if all(not t.is_alive() for t in self._threads):
                return
            self._stopping.wait(poll)

    def stop(self, grace: float = 3.0) -> dict[str, int | None]:
        """Stop every child (SIGINT, then SIGTERM, then SIGKILL); returns exit codes."""
        self._stopping.set()
        procs = {n: c.proc for n, c in self._children.items() if c.proc is not None}
        for p in procs.values():
            self._signal_group(p, signal.SIGINT)
        for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 1.0)):
            t_end = time.monotonic() + wait
            while time.monotonic() < t_end and any(p.poll() is None for p in procs.values()):
                time.sleep(0.05)
            for p in procs.values():
                if p.poll() is None:
                    self._signal_group(p, sig)
        for p in procs.values():
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=2.0)
        for t in self._threads:
            t.join(timeout=2.0)
        return {n: p.poll() for n, p in procs.items()}

    # -- internals ------------------------------------------------------------------------
    def _log(self, name: str, line: str) -> None:
        with self._out_lock:
            self._out.write(f"[{name}] {line}")
            if not line.endswith("\n"):
                self._out.write("\n")
            self._out.flush()

    @staticmethod
    def _signal_group(p: subprocess.Popen[str], sig: int) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(p.pid, sig)

    def _spawn(self, child: _Child) -> None:
        env = dict(self._env, **child.spec.env)
        env.setdefault("PYTHONUNBUFFERED", "1")
        child.proc = subprocess.Popen(
            list(child.spec.argv),
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
            preexec_fn=_die_with_parent,
        )
        child.starts += 1
        self._log(child.spec.name, f"started (pid {child.proc.pid}, start #{child.starts})")

    def _watch(self, child: _Child) -> None:
        while True:
            proc = child.proc
            assert proc is not None and proc.stdout is not None
            for line in proc.stdout:
                self._log(child.spec.name, line)
            code = proc.wait()
            child.exit_codes.append(code)
            if self._on_exit is not None:
                self._on_exit(child.spec.name, code)
            if self._stopping.is_set():
                return
            self._log(child.spec.name, f"exited with code {code}")
            spec = child.spec
            if not spec.respawn or child.starts > spec.max_respawns:
                if spec.respawn:
                    self._log(spec.name, f"not respawning: {spec.max_respawns} respawns used")
                return
            if self._stopping.wait(spec.respawn_delay):
                return
            self._log(spec.name, "respawning")
            self._spawn(child)
