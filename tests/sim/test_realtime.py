"""RateLoop: paced ticks, stop event, duration, overruns (on a simulated clock: exact)."""

from __future__ import annotations

import itertools
import threading

import numpy as np
import pytest

from robostar_sim.exceptions import ConfigError
from robostar_sim.realtime import RateLoop, SimLoop


class SimClock:
    """A monotonic clock that moves only when the loop waits or the body works (the rates
    below have periods that are exact binary fractions, so tick counts are exact)."""

    def __init__(self, t: float = 64.0) -> None:
        self.t = t
        self.waits: list[float] = []

    def __call__(self) -> float:
        return self.t

    def wait(self, seconds: float) -> None:
        self.waits.append(seconds)
        self.t += seconds


def test_ticks_are_paced_on_absolute_deadlines_and_duration_ends_the_loop() -> None:
    clock = SimClock()
    ticks = []
    for t in RateLoop(64.0, duration_s=0.25, clock=clock, wait=clock.wait):
        ticks.append(t)
        clock.t += 1 / 256  # the body's work shortens the wait, it does not shift the deadlines
    assert len(ticks) == 16
    np.testing.assert_allclose(np.diff(ticks), 1 / 64, atol=1e-12)
    np.testing.assert_allclose(clock.waits, 3 / 256, atol=1e-12)
    assert all(b > a for a, b in itertools.pairwise(ticks))


def test_stop_event_ends_the_loop() -> None:
    stop = threading.Event()
    clock = SimClock()
    n = 0
    for _ in RateLoop(1000.0, stop=stop, clock=clock, wait=clock.wait):
        n += 1
        if n == 5:
            stop.set()
    assert n == 5


def test_slow_body_counts_overruns_instead_of_bursting() -> None:
    clock = SimClock()
    loop = RateLoop(256.0, duration_s=40 / 256, clock=clock, wait=clock.wait)
    ticks = []
    for t in loop:
        ticks.append(t)
        clock.t += 4 / 256  # four periods of work per tick
    assert len(ticks) == 10  # one tick per four periods of work, never a catch-up burst
    np.testing.assert_allclose(np.diff(ticks), 4 / 256, atol=1e-12)
    assert loop.overruns == 30  # three periods skipped after each tick


def test_wall_clock_loop_runs_and_stops() -> None:
    """The default clock and wait (behaviour only: no timing asserted)."""
    ticks = list(RateLoop(100.0, duration_s=0.05))
    assert len(ticks) >= 1 and all(b > a for a, b in itertools.pairwise(ticks))


def test_rate_must_be_positive() -> None:
    with pytest.raises(ConfigError, match="rate_hz"):
        RateLoop(0.0)


class CostlySim:
    """A simulation whose every step costs ``cost`` seconds of the simulated wall clock."""

    def __init__(self, clock: SimClock, period: float, cost: float) -> None:
        self.clock, self.control_period, self.cost = clock, period, cost
        self.time = 0.0

    def step(self, now: float) -> None:
        self.time += self.control_period
        self.clock.t += self.cost


def _run(cost: float, *, seconds: float = 0.5) -> tuple[CostlySim, SimLoop]:
    clock = SimClock()
    sim = CostlySim(clock, 1 / 256, cost)
    loop = RateLoop(256.0, duration_s=seconds, clock=clock, wait=clock.wait)
    runner = SimLoop(sim, loop, now=clock)
    runner.run()
    return sim, runner


def test_sim_loop_keeps_simulation_time_on_the_wall_clock() -> None:
    sim, runner = _run(cost=1 / 1024)  # a step takes a quarter period: one step per tick
    assert sim.time == pytest.approx(0.5, abs=1 / 256)
    assert runner.lag_s == pytest.approx(-1 / 256)  # each tick simulates the period ahead


def test_sim_loop_catches_up_missed_ticks_but_at_most_ten_periods_per_tick() -> None:
    # a step costs 1.5 periods: the loop skips ticks and catches up with several steps each
    sim, runner = _run(cost=1.5 / 256)
    assert runner.lag_s > 0.1  # overloaded: the simulation falls behind ...
    assert sim.time > 0.25  # ... but keeps moving
    # with a cost of 20 periods per step every tick runs the cap of 10 steps at most
    clock = SimClock()
    heavy = CostlySim(clock, 1 / 256, 20 / 256)
    counts: list[int] = []
    before = {"t": heavy.time}

    class Counting(RateLoop):
        def __iter__(self):
            for tick in super().__iter__():
                before["t"] = heavy.time
                yield tick
                counts.append(round((heavy.time - before["t"]) * 256))

    SimLoop(heavy, Counting(256.0, duration_s=2.0, clock=clock, wait=clock.wait), now=clock).run()
    assert max(counts) == 10 and min(counts) >= 1


def test_sim_loop_rejects_a_zero_catch_up() -> None:
    clock = SimClock()
    with pytest.raises(ConfigError):
        SimLoop(CostlySim(clock, 0.01, 0.0), RateLoop(100.0, clock=clock), max_catch_up=0)


def test_sim_loop_starts_in_the_background_and_stops_on_request() -> None:
    """The node's lifecycle: construct, start() (a thread), stop() (ends it and joins)."""
    clock = SimClock()
    sim = CostlySim(clock, 1 / 256, 0.0)
    stepped = threading.Event()

    def wait(seconds: float) -> None:  # simulated wall clock; lets the test thread run
        clock.wait(seconds)
        stepped.set()
        threading.Event().wait(0.001)

    runner = SimLoop(sim, RateLoop(256.0, clock=clock, wait=wait), now=clock)
    runner.start()
    assert stepped.wait(5.0)
    runner.stop(timeout=5.0)
    assert runner._thread is not None and not runner._thread.is_alive()
    done = sim.time
    assert done > 0
    threading.Event().wait(0.02)
    assert sim.time == done  # nothing steps after stop()
