"""`RateLoop`: a fixed-rate loop on the monotonic wall clock (absolute deadlines, no drift);
`SimLoop`: a simulation kept on the wall clock by such a loop."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

from robostar_sim.exceptions import ConfigError

__all__ = ["RateLoop", "SimLoop"]


class RateLoop:
    """Iterate at `rate_hz`, yielding the monotonic time [s] of each tick.

    Deadlines are absolute (t0 + k / rate), so a late tick does not shift later ones; when more
    than one period late, the loop skips the missed ticks instead of bursting (`overruns` counts
    them).

    Args:
        rate_hz: Tick rate [Hz], > 0.
        duration_s: Stop after this long [s]; None = until `stop` is set.
        stop: Event that ends the loop at the next tick.
        clock: monotonic time source [s] (default ``time.monotonic``).
        wait: ``wait(seconds)`` until the next deadline (default: the stop event's wait, which
            wakes early when stopped, or ``time.sleep`` for the last 2 ms). Tests pass a
            simulated clock and a ``wait`` that advances it.
    """

    def __init__(
        self,
        rate_hz: float,
        *,
        duration_s: float | None = None,
        stop: threading.Event | None = None,
        clock: Callable[[], float] = time.monotonic,
        wait: Callable[[float], object] | None = None,
    ) -> None:
        if not rate_hz > 0:
            raise ConfigError(f"rate_hz must be > 0, got {rate_hz!r}")
        self.period = 1.0 / rate_hz
        self.duration_s = duration_s
        self.stop = stop or threading.Event()
        self.overruns = 0
        self._clock = clock
        self._wait = wait or self._wait_wall

    def _wait_wall(self, delay: float) -> None:
        if delay > 0.002:
            self.stop.wait(delay)  # wakes early when stopped
        else:
            time.sleep(delay)

    def __iter__(self) -> Iterator[float]:
        clock = self._clock
        t0 = clock()
        k = 0
        while not self.stop.is_set():
            now = clock()
            if self.duration_s is not None and now - t0 >= self.duration_s:
                return
            yield now
            k += 1
            deadline = t0 + k * self.period
            now = clock()
            if now > deadline + self.period:  # fell behind: skip, do not burst
                missed = int((now - deadline) / self.period)
                self.overruns += missed
                k += missed
                deadline = t0 + k * self.period
            delay = deadline - clock()
            if delay > 0:
                self._wait(delay)


class SimLoop:
    """Keeps a simulation on the wall clock: each tick of a :class:`RateLoop` at the control
    rate runs the control periods that are due, at most ``max_catch_up`` of them, so an
    overloaded machine slows the simulation down instead of spiralling.

    Args:
        sim: anything with ``time`` [s], ``control_period`` [s] and ``step(now)`` (a
            :class:`~robostar_sim.sim.G1Sim`).
        loop: the rate loop (its ticks are wall-clock times [s]).
        now: the reference clock passed to ``sim.step`` (the node passes ROS time) [s].
        lock: held around each step (the node's callbacks touch the simulation too).
        max_catch_up: most periods run in one tick.

    Attributes:
        lag_s: how far the simulation is behind the wall clock after the latest tick [s]
            (-1 period when keeping up: a tick simulates the period that starts with it).
    """

    def __init__(
        self,
        sim: Any,
        loop: RateLoop,
        *,
        now: Callable[[], float] = time.monotonic,
        lock: threading.Lock | None = None,
        max_catch_up: int = 10,
    ) -> None:
        if max_catch_up < 1:
            raise ConfigError(f"max_catch_up must be >= 1, got {max_catch_up}")
        self.sim = sim
        self.loop = loop
        self.now = now
        self.lock = lock or threading.Lock()
        self.max_catch_up = max_catch_up
        self.lag_s = 0.0
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Run in a background thread until :meth:`stop`."""
        self._thread = threading.Thread(target=self.run, name="g1-sim", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 2.0) -> None:
        """End the loop (its rate loop's ``stop`` event) and join the thread."""
        self.loop.stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def run(self) -> None:
        """Step until the loop ends (its ``stop`` event or ``duration_s``)."""
        period = self.sim.control_period
        t0_wall, t0_sim = None, self.sim.time
        for tick in self.loop:
            if t0_wall is None:
                t0_wall = tick
            due = round((tick - t0_wall) / period) + 1
            done = round((self.sim.time - t0_sim) / period)
            for _ in range(max(1, min(self.max_catch_up, due - done))):
                now = self.now()
                with self.lock:
                    self.sim.step(now)
            self.lag_s = (tick - t0_wall) - (self.sim.time - t0_sim)
