"""Minimum-jerk in-between frames of the 133-D format (co-articulation between two poses).

One formula for every place that joins two pieces of motion (the lexicon baseline joining
dictionary clips, fingerspelling spliced into generated motion): the transition lasts
``clip(round(fps * (0.1 + 0.6 d)), 3, 12)`` frames, ``d`` the larger distance the two wrists
travel [m], so a longer reach takes longer, and the frames follow the minimum-jerk profile
``10u^3 - 15u^4 + 6u^5`` (Flash & Hogan, 1985) in joint space.
"""

from __future__ import annotations

import numpy as np

from robostar_core.motion.fk import BuiltinSkeleton

__all__ = ["min_jerk", "transition", "transition_length"]


def min_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk easing ``10u^3 - 15u^4 + 6u^5`` on [0, 1] (clipped outside)."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u * u)


def _wrists(skeleton: BuiltinSkeleton, frames: np.ndarray) -> np.ndarray:
    fk = skeleton.forward(frames)
    return np.stack([fk.joint("left_wrist"), fk.joint("right_wrist")], axis=1)  # (n, 2, 3)


def transition_length(
    a: np.ndarray, b: np.ndarray, *, fps: float, skeleton: BuiltinSkeleton | None = None
) -> int:
    """Frames of the transition from pose ``a`` to pose ``b`` (133,) at ``fps``."""
    sk = skeleton if skeleton is not None else BuiltinSkeleton()
    w = _wrists(sk, np.stack([a, b]).astype(np.float32))
    dist = float(np.linalg.norm(w[1] - w[0], axis=-1).max())
    return int(np.clip(round(fps * (0.1 + 0.6 * dist)), 3, 12))


def transition(
    a: np.ndarray, b: np.ndarray, *, fps: float, skeleton: BuiltinSkeleton | None = None
) -> np.ndarray:
    """Minimum-jerk in-between frames (n, 133) from pose ``a`` to pose ``b``, both exclusive."""
    n = transition_length(a, b, fps=fps, skeleton=skeleton)
    u = min_jerk(np.arange(1, n + 1) / (n + 1))[:, None]
    return ((1 - u) * np.asarray(a, np.float32) + u * np.asarray(b, np.float32)).astype(np.float32)
