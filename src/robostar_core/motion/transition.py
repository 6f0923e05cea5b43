"""Minimum-jerk in-between frames of the 133-D format (co-articulation between two poses).

One formula for every place that joins two pieces of motion (the lexicon baseline joining
dictionary clips, fingerspelling spliced into generated motion): the transition lasts
``clip(round(fps * (0.1 + 0.6 d)), 3, 12)`` frames, ``d`` the larger distance the two wrists
travel [m], so a longer reach takes longer, and the frames follow the minimum-jerk profile
``10u^3 - 15u^4 + 6u^5`` (Flash & Hogan, 1985) in joint space. With ``max_speed`` the
transition is also long enough that no manual joint (arms and hands) exceeds that speed at
the profile's peak (1.875 times the mean speed), up to :data:`MAX_SECONDS`.
"""

from __future__ import annotations

import numpy as np

from robostar_core.motion.fk import BuiltinSkeleton
from robostar_core.motion.layout import MANUAL

__all__ = [
    "MAX_SECONDS",
    "max_frames",
    "min_jerk",
    "transition",
    "transition_length",
    "trim_rest",
]

MAX_SECONDS = 1.0
"""Longest transition with ``max_speed`` [s]."""
_PEAK = 1.875  # peak / mean speed of the minimum-jerk profile


def min_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk easing ``10u^3 - 15u^4 + 6u^5`` on [0, 1] (clipped outside)."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u * u)


def max_frames(fps: float) -> int:
    """Longest transition with ``max_speed`` at ``fps`` [frames] (:data:`MAX_SECONDS`)."""
    return int(np.ceil(MAX_SECONDS * fps))


def _wrists(skeleton: BuiltinSkeleton, frames: np.ndarray) -> np.ndarray:
    fk = skeleton.forward(frames)
    return np.stack([fk.joint("left_wrist"), fk.joint("right_wrist")], axis=1)  # (n, 2, 3)


def transition_length(
    a: np.ndarray,
    b: np.ndarray,
    *,
    fps: float,
    skeleton: BuiltinSkeleton | None = None,
    max_speed: float | None = None,
) -> int:
    """Frames of the transition from pose ``a`` to pose ``b`` (133,) at ``fps``; with
    ``max_speed`` [rad/s] no manual joint moves faster (at most :func:`max_frames`)."""
    sk = skeleton if skeleton is not None else BuiltinSkeleton()
    w = _wrists(sk, np.stack([a, b]).astype(np.float32))
    dist = float(np.linalg.norm(w[1] - w[0], axis=-1).max())
    n = int(np.clip(round(fps * (0.1 + 0.6 * dist)), 3, 12))
    if max_speed is not None:
        delta = float(np.abs(np.asarray(b, float)[MANUAL] - np.asarray(a, float)[MANUAL]).max())
        n = max(n, min(max_frames(fps), int(np.ceil(_PEAK * delta * fps / max_speed)) - 1))
    return n


def transition(
    a: np.ndarray,
    b: np.ndarray,
    *,
    fps: float,
    skeleton: BuiltinSkeleton | None = None,
    max_speed: float | None = None,
) -> np.ndarray:
    """Minimum-jerk in-between frames (n, 133) from pose ``a`` to pose ``b``, both exclusive
    (:func:`transition_length`)."""
    n = transition_length(a, b, fps=fps, skeleton=skeleton, max_speed=max_speed)
    u = min_jerk(np.arange(1, n + 1) / (n + 1))[:, None]
    return ((1 - u) * np.asarray(a, np.float32) + u * np.asarray(b, np.float32)).astype(np.float32)


def trim_rest(data: np.ndarray, *, active_fraction: float = 0.5) -> np.ndarray:
    """Cut the leading and trailing rest of an isolated-sign clip.

    A dictionary clip starts and ends at rest. Frames before the first and after the last
    frame whose distance from the clip's rest pose (its first frame, in the :data:`MANUAL`
    dimensions [rad]) reaches ``active_fraction`` of the clip's largest distance are cut.

    Args:
        data: (T, 133) clip [rad], starting at rest.
        active_fraction: share of the clip's largest distance from rest that marks a frame
            as part of the sign.

    Returns:
        (T', 133), T' >= 1, a contiguous slice of ``data``.
    """
    x = np.asarray(data, dtype=np.float32)
    dist = np.linalg.norm(x[:, MANUAL] - x[:1, MANUAL], axis=1)  # (T,)
    if dist.max() <= 1e-6:
        return x[: max(1, len(x))]
    active = np.flatnonzero(dist >= active_fraction * dist.max())
    return x[active[0] : active[-1] + 1]
