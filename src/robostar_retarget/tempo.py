"""Playing a joint trajectory faster, chunk by chunk, at a fixed output rate.

:class:`TempoWarp` re-times a stream of joint frames sampled at the reference rate: at tempo
``r`` output frame ``k+1`` lies ``r`` input frames after output frame ``k`` (linear
interpolation between input frames), so the motion takes ``1/r`` of its time while every output
frame is still ``1 / fps`` after the previous one. The tempo may change from one chunk to the
next; the first output frame is the first input frame and :meth:`TempoWarp.finish` ends on the
last input frame exactly, so a sentence starts and ends on its own poses at any tempo.

Joint speeds scale by the tempo: :func:`tempo_cap` is the highest tempo at which a chunk's
finite-difference speeds stay within a per-joint limit; a new chunk's tempo also plays the
input frames still :attr:`TempoWarp.pending` from the chunk before, so its cap counts them.

An output step that spans an input frame cuts its corner: the straight path between the two
output frames is not on the input's path, and nothing upstream checked it. Where the two
hands pass each other fast and close, that chord can go through the other hand although every
input frame and input path is clear (a soak at tempo 1.3: 25.6 mm at the output frame, 8.6 mm
through a quarter of the way to the next, the hands passing at ~3 m/s). Given a ``clearance``
function (the retargeter's :meth:`~robostar_retarget.retargeter.Retargeter.hands_clearance`),
the warp checks each corner-cutting step at ``path_samples`` interior points; where it comes
closer than ``path_margin``, the output frame is taken at the spanned input frame instead
(a step along the input's own path, locally slower, never faster) when that is clearer.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["TempoWarp", "tempo_cap"]


def tempo_cap(
    frames: np.ndarray, fps: float, limits: np.ndarray, *, previous: np.ndarray | None = None
) -> float:
    """The largest tempo [-] at which ``frames`` (k, n) [rad] at ``fps`` keep every joint's
    speed ``<= limits`` (n,) [rad/s] (``inf`` when nothing moves). ``previous`` (n,): the frame
    before the chunk, so the step into it counts too."""
    q = np.atleast_2d(np.asarray(frames, dtype=np.float64))
    if previous is not None:
        q = np.vstack([np.asarray(previous, dtype=np.float64)[None], q])
    if len(q) < 2:
        return float("inf")
    speed = np.abs(np.diff(q, axis=0)).max(axis=0) * fps  # (n,) [rad/s] at tempo 1
    moving = speed > 1e-12
    if not moving.any():
        return float("inf")
    return float(np.min(np.asarray(limits, dtype=np.float64)[moving] / speed[moving]))


class TempoWarp:
    """Streaming time-warp of one utterance's joint frames (module docstring).

    Positions are in input frames: ``_pos`` is where the next output frame samples the input,
    ``_base`` the input index of ``_buf[0]``.
    """

    def __init__(
        self,
        clearance: Callable[[np.ndarray], np.ndarray] | None = None,
        *,
        path_margin: float = 0.01,
        path_samples: int = 3,
    ) -> None:
        """Args:
        clearance: (B, n) poses -> (B,) clearance [m] (``inf``: nothing near); None: no
            corner check.
        path_margin: a corner-cutting step closer than this [m] is checked against the
            step to the spanned input frame.
        path_samples: interior points checked per step.
        """
        self._buf: np.ndarray | None = None  # input frames from _base on, (m, n)
        self._base = 0
        self._received = 0
        self._pos = 0.0
        self._last_out: float | None = None  # input position of the newest output frame
        self._last_q: np.ndarray | None = None  # the newest output frame
        self.clearance = clearance
        self.path_margin = float(path_margin)
        self._s = np.arange(1, int(path_samples) + 1) / (int(path_samples) + 1)
        self.snapped = 0  # output frames taken at an input frame by the corner check

    @property
    def pending(self) -> np.ndarray | None:
        """The input frames (m, n) from the one at or before the newest output sample on (at
        least the newest input; ``None`` before any): the next output frames still interpolate
        between them, at the next chunk's tempo (the step out of the newest output frame is
        taken at the tempo of the chunk that produces the next one), so a cap on that tempo
        must count their segments too."""
        return self._buf

    def push(self, frames: np.ndarray, tempo: float = 1.0) -> np.ndarray:
        """Append input frames (k, n); returns the output frames now determined (j, n)."""
        if not tempo >= 1.0 or not np.isfinite(tempo):
            raise ValueError(f"tempo must be finite and >= 1, got {tempo}")
        frames = np.atleast_2d(np.asarray(frames, dtype=np.float64))
        if len(frames) == 0:
            return frames
        self._buf = frames if self._buf is None else np.vstack([self._buf, frames])
        self._received += len(frames)
        if self._last_out is not None:  # the step out of the newest output frame is this chunk's
            self._pos = self._last_out + tempo
        out = []
        while self._pos <= self._received - 1:  # both neighbours of the sample are here
            i = int(self._pos)
            a = self._pos - i
            lo = self._buf[i - self._base]
            q = lo if a == 0 else (1.0 - a) * lo + a * self._buf[i + 1 - self._base]
            spans = a > 0 and self._last_out is not None and i > self._last_out  # frame i
            if spans and self._corner_blocked(q, lo):
                q, self._pos = lo, float(i)
                self.snapped += 1
            out.append(q)
            self._last_q = q
            self._last_out = self._pos
            self._pos += tempo
        newest = self._last_out if self._last_out is not None else self._pos
        keep = max(0, min(int(np.floor(newest)), self._received - 1) - self._base)
        self._buf = self._buf[keep:]
        self._base += keep
        return np.asarray(out).reshape(-1, frames.shape[1])

    def _corner_blocked(self, q: np.ndarray, corner: np.ndarray) -> bool:
        """True when the step from the last output frame to ``q`` comes closer than the
        margin and the step to the spanned input frame ``corner`` is clearer."""
        if self.clearance is None or self._last_q is None:
            return False
        a = self._last_q
        s = self._s[:, None]
        cut = float(np.min(self.clearance(a + s * (q - a))))
        if cut >= self.path_margin:
            return False
        along = float(np.min(self.clearance(a + s * (corner - a))))
        return along > cut

    def finish(self) -> np.ndarray:
        """The last input frame if no output frame sampled it yet, else nothing: (0 or 1, n)."""
        if self._buf is None:
            return np.zeros((0, 0))
        n = self._buf.shape[1]
        if self._last_out is not None and self._last_out >= self._received - 1:
            return np.zeros((0, n))
        self._last_out = float(self._received - 1)
        return self._buf[-1:].copy()
