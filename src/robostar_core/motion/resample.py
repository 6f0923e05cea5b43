"""Resampling a :class:`Motion` to another frame rate.

Joint rotations (the 44 axis-angle triplets of dims 0:120 and the jaw 120:123) are
interpolated by quaternion slerp between the two neighbouring source frames; expression
coefficients (123:133) linearly. ``method="linear"`` interpolates every dimension linearly
(cheaper; exact for small inter-frame rotation changes, which is the usual case at >= 20 fps).

Frame times: source frame i is at ``i / fps_src`` [s]; the output has
``n_out = max(1, round(T * fps / fps_src))`` frames at ``j / fps`` clamped to the last source
frame, so the duration ``T / fps`` is preserved to within one frame.
Slerp output axis-angles have angles in [0, pi] (an equivalent rotation of the input).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from robostar_core.motion.errors import MotionError
from robostar_core.motion.motion import Motion, check_fps
from robostar_core.motion.rotation import axis_angle_to_quat, quat_slerp, quat_to_axis_angle

_ROT_DIMS = slice(0, 123)  # body 10 + hands 30 + jaw 1 = 41 axis-angle triplets


def resample_array(
    data: np.ndarray,
    fps_src: float,
    fps: float,
    *,
    method: Literal["slerp", "linear"] = "slerp",
) -> np.ndarray:
    """Resample a (T, 133) array from ``fps_src`` to ``fps`` [frames/s]; returns (T', 133)."""
    fps_src, fps = check_fps(fps_src), check_fps(fps)
    if method not in ("slerp", "linear"):
        raise MotionError(f"unknown resampling method {method!r}; expected 'slerp' or 'linear'")
    data = np.asarray(data, dtype=np.float32)
    T = data.shape[0]
    n_out = max(1, round(T * fps / fps_src))
    if n_out == T and fps == fps_src:
        return data.copy()
    t_src = np.arange(n_out) * (fps_src / fps)  # fractional source index
    t_src = np.clip(t_src, 0.0, T - 1)
    i0 = np.floor(t_src).astype(np.int64)
    i1 = np.minimum(i0 + 1, T - 1)
    w = (t_src - i0).astype(np.float64)
    out = (data[i0] * (1.0 - w)[:, None] + data[i1] * w[:, None]).astype(np.float32)
    if method == "slerp":
        rot = data[:, _ROT_DIMS].reshape(T, -1, 3)
        q = axis_angle_to_quat(rot)  # (T, 41, 4)
        qi = quat_slerp(q[i0], q[i1], np.broadcast_to(w[:, None], (n_out, q.shape[1])))
        out[:, _ROT_DIMS] = quat_to_axis_angle(qi).reshape(n_out, -1).astype(np.float32)
    return out


def resample(motion: Motion, fps: float, *, method: Literal["slerp", "linear"] = "slerp") -> Motion:
    """Return ``motion`` resampled to ``fps`` [frames/s] (text and name are kept)."""
    data = resample_array(motion.data, motion.fps, fps, method=method)
    return Motion(data, fps=float(fps), text=motion.text, name=motion.name)


__all__ = ["resample", "resample_array"]
