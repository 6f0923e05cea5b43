"""Scheduling retargeted frames into a fixed-rate, correctly stamped reference stream.

Frames of an utterance arrive in bursts (whole clips, or chunks while tokens stream in).
The scheduler gives frame ``k`` of an utterance the stamp ``t_start + k / fps`` and hands
each frame out when ``now >= stamp - lead``: the controller receives every reference
``lead`` seconds before it is due, at the motion rate, so it always has a next sample to
interpolate towards.

Rules (tested):

- an utterance starts at ``max(now + lead, end of the previous utterance + gap)``: sentences
  never overlap and keep their order;
- if frames arrive late (the decoder fell behind the schedule), the rest of the utterance is
  shifted later by the delay, so spacing stays exactly ``1 / fps`` (a stall, never a jump);
- the last frame of an utterance is flagged, so the node can report FINISHED;
- the buffer is bounded (``max_frames``); an utterance that would overflow it is rejected.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

__all__ = ["ReferenceFrame", "ReferenceScheduler", "ScheduleError"]


class ScheduleError(RuntimeError):
    """Frames pushed out of protocol (unknown utterance, overflow)."""


@dataclass(frozen=True)
class ReferenceFrame:
    """One joint reference ready to publish."""

    stamp: float  # when the robot should be at this pose [s], on the scheduler's clock
    positions: np.ndarray  # (n,) [rad]
    velocities: np.ndarray  # (n,) [rad/s]
    utterance_id: str
    index: int  # frame index within the utterance
    last: bool  # the final frame of its utterance


class ReferenceScheduler:
    """Stamp and release frames at ``fps``.

    Args:
        fps: reference rate [frames/s] (the motion fps).
        lead: publish each frame this long before its stamp [s].
        gap: pause between consecutive utterances [s].
        max_frames: bound on buffered frames (all utterances together). An utterance that
            announces its length at ``begin`` reserves that many frames: it is refused whole
            when they do not fit, and its own pushes never overflow, so the robot never
            performs part of a sentence because the buffer filled up behind it.
    """

    def __init__(
        self, fps: float, *, lead: float = 0.25, gap: float = 0.3, max_frames: int = 24 * 300
    ) -> None:
        if not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.fps = float(fps)
        self.lead = float(lead)
        self.gap = float(gap)
        self.max_frames = int(max_frames)
        self._queue: deque[ReferenceFrame] = deque()
        self._open: dict[str, tuple[float, int]] = {}  # uid -> (t_start, frames pushed)
        self._pending_last: dict[str, np.ndarray] = {}
        self._last_emitted: dict[str, np.ndarray] = {}  # for finite-difference velocities
        self._end_of_schedule = -np.inf  # stamp after the last scheduled frame [s]
        self._reserved: dict[str, int] = {}  # uid -> frames announced at begin

    @property
    def buffered(self) -> int:
        return len(self._queue) + len(self._pending_last)

    def _pushed(self, uid: str) -> int:
        """Frames of an open utterance pushed so far (emitted + the one held back)."""
        return self._open[uid][1] + (uid in self._pending_last)

    def _unpushed(self, uid: str) -> int:
        """Frames an open utterance reserved and has not pushed yet."""
        return max(0, self._reserved.get(uid, 0) - self._pushed(uid))

    def _outstanding(self) -> int:
        """Frames reserved by open utterances and not pushed yet."""
        return sum(self._unpushed(uid) for uid in self._reserved)

    def begin(self, utterance_id: str, now: float, *, expected_frames: int | None = None) -> float:
        """Open an utterance; returns its start stamp [s].

        ``expected_frames``: its whole length [frames at ``fps``] when known; then it is
        admitted only if all of it fits in the buffer (else ScheduleError, nothing scheduled).
        """
        if utterance_id in self._open:
            raise ScheduleError(f"utterance {utterance_id!r} already open")
        if expected_frames is not None:
            need = int(expected_frames)
            free = self.max_frames - self.buffered - self._outstanding()
            if need > free:
                raise ScheduleError(
                    f"reference buffer full ({self.max_frames} frames): {need} frames do not "
                    f"fit in the {max(free, 0)} free; the sentence is refused before any frame "
                    "is scheduled"
                )
            self._reserved[utterance_id] = need
        t_start = max(now + self.lead, self._end_of_schedule + self.gap)
        self._open[utterance_id] = (t_start, 0)
        self._end_of_schedule = t_start
        return t_start

    def push(self, utterance_id: str, positions: np.ndarray, now: float) -> None:
        """Append frames (k, n) [rad] to an open utterance."""
        if utterance_id not in self._open:
            raise ScheduleError(f"utterance {utterance_id!r} is not open")
        positions = np.atleast_2d(np.asarray(positions, dtype=np.float64))
        extra = len(positions) - self._unpushed(utterance_id)  # beyond its reservation
        if extra > 0 and self.buffered + self._outstanding() + extra > self.max_frames:
            raise ScheduleError(f"reference buffer full ({self.max_frames} frames)")
        for q in positions:
            self._append(utterance_id, q, now, last=False)

    def end(self, utterance_id: str, now: float) -> None:
        """Close an utterance: its newest frame becomes the flagged last one."""
        if utterance_id not in self._open:
            raise ScheduleError(f"utterance {utterance_id!r} is not open")
        held = self._pending_last.pop(utterance_id, None)
        if held is not None:
            self._emit(utterance_id, held, now, last=True)
        del self._open[utterance_id]
        self._last_emitted.pop(utterance_id, None)
        self._reserved.pop(utterance_id, None)

    def due(self, now: float) -> list[ReferenceFrame]:
        """Frames whose publish time (stamp - lead) has come, in order."""
        out = []
        while self._queue and self._queue[0].stamp - self.lead <= now:
            out.append(self._queue.popleft())
        return out

    def clear(self) -> None:
        self._queue.clear()
        self._open.clear()
        self._pending_last.clear()
        self._last_emitted.clear()
        self._reserved.clear()

    # one frame is held back per open utterance so that `end` can flag it as the last
    def _append(self, uid: str, q: np.ndarray, now: float, *, last: bool) -> None:
        held = self._pending_last.get(uid)
        if held is not None:
            self._emit(uid, held, now, last=False)
        self._pending_last[uid] = q

    def _emit(self, uid: str, q: np.ndarray, now: float, *, last: bool) -> None:
        t_start, k = self._open[uid]
        stamp = t_start + k / self.fps
        if stamp - self.lead < now:  # late: shift the rest of the utterance (a stall)
            t_start += now + self.lead - stamp
            stamp = now + self.lead
        prev = self._last_emitted.get(uid)
        vel = np.zeros_like(q) if prev is None else (q - prev) * self.fps
        self._last_emitted[uid] = q
        self._queue.append(ReferenceFrame(stamp, q, vel, uid, k, last))
        self._open[uid] = (t_start, k + 1)
        self._end_of_schedule = max(self._end_of_schedule, stamp + 1.0 / self.fps)
