"""The lag policy: how far behind the speaker the robot may sign, and how it catches up.

Signing a sentence takes longer than saying it (SynthSign's 5-7-word sentences are 4-5 s of
motion, about 2 s of speech), so a steady speaker outruns the robot. A human interpreter lags
a few seconds, compresses when falling behind and leaves out what can no longer be signed in
time. The reference scheduler (:mod:`robostar_retarget.schedule`) applies this policy to every
sentence when its first frames are scheduled:

* **lag** of a sentence = when its first reference is due minus when its text arrived [s]
  (the generator stamps the arrival on the tokens; without a stamp, when the retargeter heard
  the sentence's first tokens);
* a sentence whose lag would exceed ``max_lag_s`` is **dropped**: with ``drop="newest"`` the
  new sentence itself; with ``drop="oldest"`` the oldest sentences still waiting (scheduled,
  none of their frames released) are dropped first, the later ones move up, and the new
  sentence is dropped only if it is still too late once no sentence waits (the one being
  performed ends too late);
* **tempo**: a sentence that arrives when the schedule would start it ``L`` after its text (the
  lag before any drop: how far behind the speaker the robot is) plays ``tempo(L)`` times
  faster, rising linearly from 1.0 at ``catch_up_lag_s`` to ``max_tempo`` at ``max_lag_s`` (so
  a sentence admitted by dropping an older one plays at ``max_tempo``), and the pause before it
  shrinks from ``gap`` to ``min_gap_s`` alike; the scheduler lowers the tempo of any chunk
  whose joint speeds would exceed the limit it is given (never below 1.0).

Every drop is reported (the service publishes a DROPPED event naming the reason and the lag).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["DROP_POLICIES", "LagPolicy"]

DROP_POLICIES = ("oldest", "newest")


@dataclass(frozen=True)
class LagPolicy:
    """Bounds on the lag behind the speaker and the tempo used to keep it.

    Attributes:
        max_lag_s: the latest a sentence may start after its text arrived [s]. Default 8 s:
            a sentence may wait for the one being performed (the default model signs a
            5-7-word sentence in 4.5-7 s) plus the lead and the generator's latency, but not
            for two: an interpreter a sentence behind, not two.
        drop: ``"oldest"`` (drop waiting sentences, oldest first, in favour of the new one:
            the robot skips ahead to what is being said now, as an interpreter does) or
            ``"newest"`` (refuse the sentence that would be late; what waits keeps its place).
        catch_up_lag_s: lag at and below which a sentence plays at tempo 1.0 [s].
        max_tempo: the highest tempo (1.3: fast signing that stays legible; speeds scale by
            the tempo, accelerations by its square).
        min_gap_s: the pause before a sentence played at ``max_tempo`` [s].
    """

    max_lag_s: float = 8.0
    drop: str = "oldest"
    catch_up_lag_s: float = 1.0
    max_tempo: float = 1.3
    min_gap_s: float = 0.1

    def __post_init__(self) -> None:
        if self.drop not in DROP_POLICIES:
            raise ValueError(f"drop must be one of {DROP_POLICIES}, got {self.drop!r}")
        if not self.max_lag_s > 0:  # inf: no bound (nothing dropped for lag); NaN refused
            raise ValueError(f"max_lag_s must be > 0 [s], got {self.max_lag_s}")
        if not 0 <= self.catch_up_lag_s <= self.max_lag_s:
            raise ValueError(
                f"catch_up_lag_s={self.catch_up_lag_s} must be in [0, max_lag_s={self.max_lag_s}]"
            )
        if not 1.0 <= self.max_tempo <= 3.0:
            raise ValueError(f"max_tempo must be in [1, 3], got {self.max_tempo}")
        if not self.min_gap_s >= 0:
            raise ValueError(f"min_gap_s must be >= 0 [s], got {self.min_gap_s}")

    def _urgency(self, lag_s: float) -> float:
        """0 at ``catch_up_lag_s`` and below, 1 at ``max_lag_s`` and above."""
        span = self.max_lag_s - self.catch_up_lag_s
        if lag_s <= self.catch_up_lag_s or math.isinf(span):
            return 0.0
        return 1.0 if span <= 0 else min(1.0, (lag_s - self.catch_up_lag_s) / span)

    def tempo(self, lag_s: float) -> float:
        """Playback tempo [-] of a sentence that starts ``lag_s`` after its text."""
        return 1.0 + (self.max_tempo - 1.0) * self._urgency(lag_s)

    def gap(self, lag_s: float, gap_s: float) -> float:
        """The pause before such a sentence [s], from the scheduler's ``gap_s`` down to
        ``min_gap_s`` (never longer than ``gap_s``)."""
        low = min(self.min_gap_s, gap_s)
        return gap_s + (low - gap_s) * self._urgency(lag_s)

    def too_late(self, lag_s: float) -> bool:
        return lag_s > self.max_lag_s
