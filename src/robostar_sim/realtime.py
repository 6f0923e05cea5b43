"""`RateLoop`: a fixed-rate loop on the monotonic wall clock (absolute deadlines, no drift)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

from robostar_sim.exceptions import ConfigError

__all__ = ["RateLoop"]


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
