"""Splicing fingerspelled words into a motion, whole (:func:`insert`) or streamed
(:class:`StreamSplicer`, the retarget node's), with minimum-jerk transitions in and out at a
quiet frame near the requested one (:func:`~robostar_core.motion.transition.transition`)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.fingerspelling.alphabet import spelling
from robostar_core.motion.fingerspelling.speller import Fingerspeller, SpelledWord
from robostar_core.motion.transition import transition

__all__ = ["StreamSplicer", "insert"]


def _quiet_frame(buf: np.ndarray, base: int, target: int, radius: int, first: int) -> int:
    """The splice point for ``target``: the frame in ``[target - radius, target + radius]`` ∩
    ``[max(1, first), T - 1]`` where the manual dimensions move least (a sign boundary; the
    nearest on a tie), ``T`` when ``target >= T``. ``buf`` holds the input frames
    ``[base, T)``; ``first`` (the next frame not yet emitted, >= base + 1) bounds the choice."""
    T = base + len(buf)
    if target >= T or T < 2:
        return T
    lo, hi = max(1, target - radius, first), min(T - 1, target + radius)
    if lo > hi:
        return min(max(first, 1), T)
    manual = buf[lo - 1 - base : min(T, hi + 2) - base, : layout.RIGHT_HAND.stop]
    speed = np.linalg.norm(np.diff(manual, axis=0), axis=-1)  # speed[k]: frame lo-1+k -> +1
    n = hi - lo + 1
    into = speed[:n]
    out = np.r_[speed[1:], speed[-1]][:n]  # the last frame of the motion: its speed into it
    cost = into + out + 1e-3 * np.abs(np.arange(lo, hi + 1) - target)
    return lo + int(np.argmin(cost))


def _spliced(
    speller: Fingerspeller,
    words: Sequence[str],
    before: np.ndarray,
    after: np.ndarray | None,
    fps: float,
) -> tuple[np.ndarray, list[tuple[SpelledWord, int]]]:
    """Transition in + the spelled words + transition out (to ``after``, or back to
    ``before``); consecutive words are joined at the fingerspelling place by a hold of the
    timing's ``word_gap_s`` and a transition. Returns the frames and each word with its
    offset."""
    end = before if after is None else after
    v = speller.timing.transition_speed
    sk = speller.skeleton
    frames: list[np.ndarray] = []
    placed: list[tuple[SpelledWord, int]] = []
    prev, n = before, 0
    for k, word in enumerate(words):
        spelled = speller.spell(word, fps=fps, base_from=prev, base_to=end)
        if k:  # the pause between two spelled words
            gap = np.repeat(prev[None], speller.timing.gap_frames(fps), axis=0)
            frames.append(gap.astype(np.float32))
            n += len(gap)
        join = transition(prev, spelled.data[0], fps=fps, skeleton=sk, max_speed=v)
        frames.append(join)
        n += len(join)
        placed.append((spelled, n))
        frames.append(spelled.data)
        n += len(spelled.data)
        prev = spelled.data[-1]
    frames.append(transition(prev, end, fps=fps, skeleton=sk, max_speed=v))
    if after is None:
        frames.append(before[None].astype(np.float32))  # end where the motion ended
    return np.concatenate(frames), placed


def insert(
    data: np.ndarray,
    words: Iterable[tuple[str, int]],
    *,
    fps: float = layout.DEFAULT_FPS,
    speller: Fingerspeller | None = None,
    snap_s: float = 0.25,
) -> tuple[np.ndarray, list[tuple[SpelledWord, int]]]:
    """Splice fingerspelled ``(word, frame)`` pairs into a whole (T, 133) motion.

    Each word goes in before the quietest frame within ``snap_s`` of its frame and not before
    the previous splice (a frame at or past the end appends it; frame 0 becomes 1, so the word
    starts from a frame of the motion); words planned within ``2 snap_s`` of each other are
    spelled one after the other without leaving the fingerspelling place. Returns the new
    motion and, per word, its :class:`SpelledWord` and the frame where its first letter starts
    in the new motion.
    """
    splicer = StreamSplicer(words, fps=fps, speller=speller, snap_s=snap_s)
    out = np.concatenate([splicer.push(np.asarray(data, np.float32)), splicer.finish()])
    return out, splicer.placed


@dataclass
class _Pending:
    word: str
    at: int


class StreamSplicer:
    """Splice fingerspelled words into a motion that arrives in chunks (causal).

    ``push(frames)`` returns the frames that are final; a pending word holds back the frames
    from ``at - snap`` on until the frames up to ``at + snap`` are in, so that its splice
    point can be chosen (:func:`insert` documents the rule). ``finish()`` flushes the rest
    (words planned past the end are appended there). Words planned within ``2 snap`` of the
    first of a group are spelled in one splice, one after the other. Memory: the frames from
    the last emitted one on (a pending word's window at most).

    Args:
        words: ``(word, frame)`` pairs, frames of the incoming motion.
        fps: frame rate of the incoming motion [frames/s].
        speller: the :class:`Fingerspeller` (default: shipped alphabet, default timing).
        snap_s: how far a splice point may move to a quiet frame [s].
    """

    def __init__(
        self,
        words: Iterable[tuple[str, int]],
        *,
        fps: float = layout.DEFAULT_FPS,
        speller: Fingerspeller | None = None,
        snap_s: float = 0.25,
    ) -> None:
        self.fps = float(fps)
        self.speller = speller if speller is not None else Fingerspeller()
        self.snap = max(0, round(snap_s * self.fps))
        self._pending = sorted(
            (_Pending(str(w), max(0, int(f))) for w, f in words), key=lambda p: p.at
        )
        for p in self._pending:
            spelling(p.word)  # fail at once, not mid-stream
        self._buf = np.zeros((0, layout.DIM), np.float32)  # input frames [_base, _seen)
        self._base = 0
        self._next = 0  # next input frame to emit
        self._out = 0  # frames emitted so far
        self.placed: list[tuple[SpelledWord, int]] = []

    @property
    def _seen(self) -> int:
        return self._base + len(self._buf)

    def _take(self, stop: int) -> np.ndarray:
        """Emit the input frames [_next, stop)."""
        frames = self._buf[self._next - self._base : stop - self._base]
        self._out += stop - self._next
        self._next = stop
        return frames

    def _emit(self, final: bool) -> np.ndarray:
        out: list[np.ndarray] = []
        T = self._seen
        while self._pending:
            p = self._pending[0]
            # the splice point's cost needs the speed into and out of frame at + snap
            if not final and p.at + self.snap + 2 > T:
                break
            s = 0 if T == 0 else _quiet_frame(self._buf, self._base, p.at, self.snap, self._next)
            out.append(self._take(s))
            before = self._buf[s - 1 - self._base] if s >= 1 else np.zeros(layout.DIM, np.float32)
            after = self._buf[s - self._base] if s < T else None
            group = [q.word for q in self._pending if q.at - p.at <= 2 * self.snap]
            frames, placed = _spliced(self.speller, group, before, after, self.fps)
            self.placed += [(w, self._out + offset) for w, offset in placed]
            out.append(frames)
            self._out += len(frames)
            del self._pending[: len(group)]
        hold_from = T if final or not self._pending else self._pending[0].at - self.snap
        out.append(self._take(min(T, max(self._next, hold_from))))
        keep = max(self._base, self._next - 1)  # the frame before a later splice point
        self._buf, self._base = self._buf[keep - self._base :], keep
        return np.concatenate(out) if out else np.zeros((0, layout.DIM), np.float32)

    def push(self, frames: np.ndarray) -> np.ndarray:
        """Feed (k, 133) new frames; returns the frames that are final now."""
        frames = np.asarray(frames, np.float32).reshape(-1, layout.DIM)
        if len(frames):
            self._buf = np.concatenate([self._buf, frames])
        return self._emit(final=False)

    def finish(self) -> np.ndarray:
        """No more frames: the rest, with every word still pending."""
        return self._emit(final=True)
