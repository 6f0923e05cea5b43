"""RateLoop: paced ticks on the monotonic clock, stop event, duration."""

from __future__ import annotations

import itertools
import threading
import time

import pytest

from robostar_sim.exceptions import ConfigError
from robostar_sim.realtime import RateLoop


def test_ticks_are_paced_and_duration_ends_the_loop() -> None:
    t0 = time.monotonic()
    ticks = list(RateLoop(50.0, duration_s=0.3))
    elapsed = time.monotonic() - t0
    assert 0.28 <= elapsed < 1.5
    assert all(b > a for a, b in itertools.pairwise(ticks))
    assert 3 <= len(ticks) <= 16  # 15 at 50 Hz; fewer only when the machine is overloaded


def test_stop_event_ends_the_loop() -> None:
    stop = threading.Event()
    n = 0
    for _ in RateLoop(1000.0, stop=stop):
        n += 1
        if n == 5:
            stop.set()
    assert n == 5


def test_slow_body_counts_overruns_instead_of_bursting() -> None:
    loop = RateLoop(200.0, duration_s=0.2)
    n = 0
    for _ in loop:
        n += 1
        time.sleep(0.02)  # four periods per tick
    assert loop.overruns > 0
    assert n <= 12  # ~0.2 s / 0.02 s, no catch-up burst


def test_rate_must_be_positive() -> None:
    with pytest.raises(ConfigError, match="rate_hz"):
        RateLoop(0.0)
