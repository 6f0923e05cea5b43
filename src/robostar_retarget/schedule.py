"""Scheduling retargeted frames into a fixed-rate, correctly stamped reference stream.

Frames of an utterance arrive in bursts (whole clips, or chunks while tokens stream in).
The scheduler gives frame ``k`` of an utterance the stamp ``t_start + k / fps`` and hands
each frame out when ``now >= stamp - lead``: the controller receives every reference
``lead`` seconds before it is due, at the motion rate, so it always has a next sample to
interpolate towards.

Rules (tested):

- an utterance starts at ``max(now + start_delay, end of the previous utterance + gap)``
  (``start_delay`` <= ``lead``, by default equal): sentences
  never overlap and keep their order;
- if frames arrive late (the decoder fell behind the schedule), the rest of the utterance is
  shifted later by the delay, so spacing stays exactly ``1 / fps`` (a stall, never a jump);
- the last frame of an utterance is flagged, so the node can report FINISHED;
- the buffer is bounded (``max_frames``); an utterance that would overflow it is rejected;
- with a :class:`~robostar_retarget.lag.LagPolicy`, an utterance that would start more than
  ``max_lag_s`` after its text arrived is dropped (or the oldest waiting ones are, and the
  later ones move up), and an admitted one plays faster the later it starts, each chunk
  re-timed by :class:`~robostar_retarget.tempo.TempoWarp` (frames stay ``1 / fps`` apart,
  stamps stay the time the robot should be there) at a tempo its joint speeds allow.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from robostar_retarget.lag import LagPolicy
from robostar_retarget.tempo import TempoWarp, tempo_cap

__all__ = [
    "Admission",
    "Drop",
    "LagDropError",
    "ReferenceFrame",
    "ReferenceScheduler",
    "ScheduleError",
]


class ScheduleError(RuntimeError):
    """Frames pushed out of protocol (unknown utterance, overflow)."""


class LagDropError(ScheduleError):
    """The lag policy refused an utterance: it would start too long after its text.

    Attributes:
        lag_s: when it would have started minus when its text arrived [s].
    """

    def __init__(self, message: str, *, lag_s: float) -> None:
        super().__init__(message)
        self.lag_s = float(lag_s)


@dataclass(frozen=True)
class ReferenceFrame:
    """One joint reference ready to publish."""

    stamp: float  # when the robot should be at this pose [s], on the scheduler's clock
    positions: np.ndarray  # (n,) [rad]
    velocities: np.ndarray  # (n,) [rad/s]
    utterance_id: str
    index: int  # frame index within the utterance
    last: bool  # the final frame of its utterance
    tempo: float = 1.0  # playback tempo of the chunk this frame came from [-]
    stall_s: float = 0.0  # how long this utterance has stalled so far (frames late) [s]
    stalls: int = 0  # how many times it has stalled so far


@dataclass(frozen=True)
class Drop:
    """A waiting utterance the lag policy dropped in favour of a newer one."""

    utterance_id: str
    lag_s: float  # the newcomer's lag that forced it [s]
    reason: str


@dataclass(frozen=True)
class Admission:
    """How :meth:`ReferenceScheduler.admit` scheduled an utterance.

    Attributes:
        start: stamp of its first frame [s].
        lag_s: ``start`` minus its text's arrival [s] (``None`` without an arrival time).
        tempo: its playback tempo (chunks may play slower where joint speeds demand it).
        gap_s: the pause before it [s].
        dropped: waiting utterances dropped to admit it, oldest first.
    """

    start: float
    lag_s: float | None
    tempo: float
    gap_s: float
    dropped: tuple[Drop, ...] = ()


@dataclass
class _Span:
    """Where an utterance sits in the schedule."""

    start: float  # stamp of its first frame [s]
    end: float  # stamp after its newest frame [s]
    gap: float  # pause before it [s]
    closed: bool = False


class ReferenceScheduler:
    """Stamp and release frames at ``fps``.

    Args:
        fps: reference rate [frames/s] (the motion fps).
        lead: publish each frame this long before its stamp [s].
        start_delay: the least time from scheduling a frame to its stamp [s], at most
            ``lead`` (default: ``lead``): an utterance starts ``start_delay`` after it is
            admitted on an idle schedule, and a frame that comes later than that is late (the
            rest of its utterance shifts, a stall). Below ``lead``, a new sentence's first
            frames go out at once and the robot starts sooner; later frames still go out
            ``lead`` ahead whenever they are ready in time.
        gap: pause between consecutive utterances [s].
        max_frames: bound on buffered frames (all utterances together). An utterance that
            announces its length at ``begin`` reserves that many frames: it is refused whole
            when they do not fit, and its own pushes never overflow, so the robot never
            performs part of a sentence because the buffer filled up behind it.
        policy: the lag policy (``None``: no lag bound, tempo 1.0, as without one).
        speed_limits: (n,) joint speed limits [rad/s] a faster tempo must respect (the one
            joint-limit table's ``command_velocity``: what the simulator and the bridge clamp
            a reference to); ``None``: the tempo is not capped by speed.
        clearance: (B, n) poses -> (B,) clearance between the hands [m]: a faster tempo's
            steps that cut an input frame's corner close to the other hand take that frame
            instead (:class:`~robostar_retarget.tempo.TempoWarp`); ``None``: no such check.
        corner_margin: how close to the other hand such a step may come [m].
    """

    def __init__(
        self,
        fps: float,
        *,
        lead: float = 0.1,
        start_delay: float | None = None,
        gap: float = 0.3,
        max_frames: int = 24 * 300,
        policy: LagPolicy | None = None,
        speed_limits: np.ndarray | None = None,
        clearance: Callable[[np.ndarray], np.ndarray] | None = None,
        corner_margin: float = 0.01,
    ) -> None:
        if not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.fps = float(fps)
        self.lead = float(lead)
        self.start_delay = self.lead if start_delay is None else float(start_delay)
        if not 0.0 <= self.start_delay <= self.lead:
            raise ValueError(f"start_delay must be in [0, lead = {lead}], got {start_delay}")
        self.gap = float(gap)
        self.max_frames = int(max_frames)
        self.policy = policy
        self.speed_limits = None if speed_limits is None else np.asarray(speed_limits, float)
        self.clearance = clearance
        self.corner_margin = float(corner_margin)
        self.corner_frames = 0  # output frames the tempo warps took at an input frame
        self._queue: deque[ReferenceFrame] = deque()
        self._open: dict[str, tuple[float, int]] = {}  # uid -> (t_start, frames emitted)
        self._inputs: dict[str, int] = {}  # uid -> input frames pushed (before re-timing)
        self._pending_last: dict[str, np.ndarray] = {}
        self._pending_tempo: dict[str, float] = {}
        self._last_emitted: dict[str, np.ndarray] = {}  # for finite-difference velocities
        self._reserved: dict[str, int] = {}  # uid -> frames announced at begin
        self._spans: dict[str, _Span] = {}  # in schedule order
        self._tempo: dict[str, float] = {}
        self._stalls: dict[str, tuple[float, int]] = {}  # (seconds, count) per open utterance
        self._warp: dict[str, TempoWarp] = {}
        self._ended = -np.inf  # stamp after the last frame of the utterances pruned from _spans

    @property
    def buffered(self) -> int:
        return len(self._queue) + len(self._pending_last)

    @property
    def _end_of_schedule(self) -> float:
        """Stamp after the last scheduled frame [s]."""
        return max([self._ended, *(sp.end for sp in self._spans.values())])

    def _pushed(self, uid: str) -> int:
        """Input frames of an open utterance pushed so far."""
        return self._inputs.get(uid, 0)

    def _unpushed(self, uid: str) -> int:
        """Frames an open utterance reserved and has not pushed yet."""
        return max(0, self._reserved.get(uid, 0) - self._pushed(uid))

    def _outstanding(self) -> int:
        """Frames reserved by open utterances and not pushed yet."""
        return sum(self._unpushed(uid) for uid in self._reserved)

    def _next_start(self, now: float, gap: float) -> float:
        """Earliest start of a new utterance: after everything scheduled or reserved."""
        busy = self._end_of_schedule + self._outstanding() / self.fps
        return max(now + self.start_delay, busy + gap)

    def begin(self, utterance_id: str, now: float, *, expected_frames: int | None = None) -> float:
        """Open an utterance without an arrival time (no lag bound); returns its start [s].
        See :meth:`admit`."""
        return self.admit(utterance_id, now, expected_frames=expected_frames).start

    def admit(
        self,
        utterance_id: str,
        now: float,
        *,
        expected_frames: int | None = None,
        text_time: float | None = None,
    ) -> Admission:
        """Open an utterance and decide when and how fast it plays.

        Args:
            expected_frames: its whole length [frames at ``fps``] when known; then it is
                admitted only if all of it fits in the buffer (else ScheduleError, nothing
                scheduled).
            text_time: when its text arrived [s, this clock]; with a policy, its lag is
                bounded and sets its tempo.

        Raises:
            ScheduleError: already open, or does not fit the buffer.
            LagDropError: the policy refused it (its :attr:`~LagDropError.lag_s` says how late).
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
        self._prune(now)
        pol = self.policy
        drops: list[Drop] = []
        lag = None if text_time is None else self._next_start(now, self.gap) - text_time
        pressure = lag  # how far behind the speaker the schedule is, before any drop
        if pol is not None and lag is not None and pol.too_late(lag):
            if pol.drop == "oldest":
                for victim in self._waiting(now):
                    drops.append(
                        Drop(
                            victim,
                            lag,
                            f"dropped for a newer sentence that would start {lag:.2f} s after "
                            f"its text (max_lag_s {pol.max_lag_s:g}); lag policy drop=oldest",
                        )
                    )
                    self._remove(victim, now)
                    lag = self._next_start(now, self.gap) - text_time
                    if not pol.too_late(lag):
                        break
            if pol.too_late(lag):
                why = (
                    "the sentence being performed ends too late"
                    if pol.drop == "oldest"
                    else "lag policy drop=newest"
                )
                raise LagDropError(
                    f"would start {lag:.2f} s after its text, more than max_lag_s "
                    f"{pol.max_lag_s:g} ({why})",
                    lag_s=lag,
                )
        tempo, gap = 1.0, self.gap
        if pol is not None and pressure is not None:
            tempo, gap = pol.tempo(pressure), pol.gap(pressure, self.gap)
        t_start = self._next_start(now, gap)
        if expected_frames is not None:
            self._reserved[utterance_id] = int(expected_frames)
        self._open[utterance_id] = (t_start, 0)
        self._inputs[utterance_id] = 0
        self._spans[utterance_id] = _Span(t_start, t_start, gap)
        self._tempo[utterance_id] = tempo
        self._warp[utterance_id] = TempoWarp(self.clearance, path_margin=self.corner_margin)
        return Admission(
            t_start, None if text_time is None else t_start - text_time, tempo, gap, tuple(drops)
        )

    def push(self, utterance_id: str, positions: np.ndarray, now: float) -> None:
        """Append frames (k, n) [rad] to an open utterance (re-timed at its tempo)."""
        if utterance_id not in self._open:
            raise ScheduleError(f"utterance {utterance_id!r} is not open")
        positions = np.atleast_2d(np.asarray(positions, dtype=np.float64))
        extra = len(positions) - self._unpushed(utterance_id)  # beyond its reservation
        if extra > 0 and self.buffered + self._outstanding() + extra > self.max_frames:
            raise ScheduleError(f"reference buffer full ({self.max_frames} frames)")
        warp = self._warp[utterance_id]
        tempo = self._tempo[utterance_id]
        if tempo > 1.0 and self.speed_limits is not None and len(positions):
            pending = warp.pending  # earlier frames this tempo will still play
            frames = positions if pending is None else np.vstack([pending, positions])
            cap = tempo_cap(frames, self.fps, self.speed_limits)
            tempo = max(1.0, min(tempo, cap))
        self._inputs[utterance_id] += len(positions)
        before = warp.snapped
        for q in warp.push(positions, tempo):
            self._append(utterance_id, q, now, tempo)
        self.corner_frames += warp.snapped - before

    def end(self, utterance_id: str, now: float) -> None:
        """Close an utterance: its newest frame becomes the flagged last one."""
        if utterance_id not in self._open:
            raise ScheduleError(f"utterance {utterance_id!r} is not open")
        for q in self._warp[utterance_id].finish():  # at the tempo of its last chunk
            self._append(utterance_id, q, now, self._pending_tempo.get(utterance_id, 1.0))
        held = self._pending_last.pop(utterance_id, None)
        tempo = self._pending_tempo.pop(utterance_id, 1.0)
        if held is not None:
            self._emit(utterance_id, held, now, last=True, tempo=tempo)
        del self._open[utterance_id]
        for d in (self._last_emitted, self._reserved, self._inputs, self._warp, self._tempo):
            d.pop(utterance_id, None)
        if utterance_id in self._spans:
            self._spans[utterance_id].closed = True

    def last_pose(self) -> np.ndarray | None:
        """(n,) the newest frame still to be released [rad] (the pose the schedule ends on,
        or where an open utterance has got to), ``None`` when everything is released."""
        if self._pending_last:
            return next(reversed(self._pending_last.values())).copy()
        return self._queue[-1].positions.copy() if self._queue else None

    def due(self, now: float) -> list[ReferenceFrame]:
        """Frames whose publish time (stamp - lead) has come, in order."""
        out = []
        while self._queue and self._queue[0].stamp - self.lead <= now:
            out.append(self._queue.popleft())
        return out

    def clear(self) -> None:
        for d in (
            self._queue, self._open, self._pending_last, self._pending_tempo,
            self._last_emitted, self._reserved, self._inputs, self._spans, self._tempo,
            self._warp, self._stalls,
        ):  # fmt: skip
            d.clear()

    # -- the lag policy's bookkeeping ----------------------------------------------------------
    def _waiting(self, now: float) -> list[str]:
        """Closed utterances none of whose frames is released yet, in schedule order."""
        return [
            uid
            for uid, sp in self._spans.items()
            if sp.closed and uid not in self._open and sp.start - self.lead > now
        ]

    def _remove(self, uid: str, now: float) -> None:
        """Take a waiting utterance out of the schedule; the later ones move up."""
        self._queue = deque(f for f in self._queue if f.utterance_id != uid)
        del self._spans[uid]
        t_free = None
        for other, sp in self._spans.items():
            if not (sp.closed and sp.start - self.lead > now) or other in self._open:
                t_free = sp.end  # playing or still streaming: stays where it is
                continue
            soonest = now + self.start_delay
            earliest = soonest if t_free is None else max(soonest, t_free + sp.gap)
            shift = min(0.0, earliest - sp.start)
            if shift < 0:
                self._queue = deque(
                    replace(f, stamp=f.stamp + shift) if f.utterance_id == other else f
                    for f in self._queue
                )
                sp.start += shift
                sp.end += shift
            t_free = sp.end

    def _prune(self, now: float) -> None:
        """Forget closed utterances whose frames are all released."""
        queued = {f.utterance_id for f in self._queue}
        for uid in [u for u, sp in self._spans.items() if sp.closed and u not in queued]:
            if self._spans[uid].end - self.lead <= now:
                self._ended = max(self._ended, self._spans.pop(uid).end)

    # one frame is held back per open utterance so that `end` can flag it as the last (and so
    # that every frame but the last knows its successor, for its velocity)
    def _append(self, uid: str, q: np.ndarray, now: float, tempo: float) -> None:
        held = self._pending_last.get(uid)
        if held is not None:
            tempo_held = self._pending_tempo.get(uid, 1.0)
            self._emit(uid, held, now, last=False, tempo=tempo_held, successor=q)
        self._pending_last[uid] = q
        self._pending_tempo[uid] = tempo

    def _emit(
        self,
        uid: str,
        q: np.ndarray,
        now: float,
        *,
        last: bool,
        tempo: float,
        successor: np.ndarray | None = None,
    ) -> None:
        """Queue frame q of `uid`. Its velocity: zero on an utterance's first frame (the
        follower reaches it from rest, by its ramp-in), the central difference of its neighbours
        inside, the backward difference on the last. Central rather than backward differences
        give the follower's cubic Hermite interpolation a smooth acceleration (with backward
        differences it swings between +4 and -2 times the frame-to-frame change within every
        frame, which the simulator's inverse-dynamics feed-forward would turn into torque
        ripple) and make the fingers overshoot their references' speed less."""
        t_start, k = self._open[uid]
        stamp = t_start + k / self.fps
        if stamp - self.start_delay < now:  # late: shift the rest of the utterance (a stall)
            shift = now + self.start_delay - stamp
            t_start += shift
            stamp = now + self.start_delay
            if k > 0:  # the first frame's delay is the start, not a stall in the motion
                total, count = self._stalls.get(uid, (0.0, 0))
                self._stalls[uid] = (total + shift, count + 1)
        prev = self._last_emitted.get(uid)
        if prev is not None and successor is not None:
            vel = (successor - prev) * (0.5 * self.fps)
        elif prev is not None:
            vel = (q - prev) * self.fps
        else:
            vel = np.zeros_like(q)
        self._last_emitted[uid] = q
        stall_s, stalls = (
            self._stalls.pop(uid, (0.0, 0)) if last else self._stalls.get(uid, (0.0, 0))
        )
        self._queue.append(ReferenceFrame(stamp, q, vel, uid, k, last, tempo, stall_s, stalls))
        self._open[uid] = (t_start, k + 1)
        span = self._spans[uid]
        if k == 0:
            span.start = stamp
        span.end = max(span.end, stamp + 1.0 / self.fps)
