"""Batched rotation conversions (numpy): axis-angle, rotation matrices, unit quaternions.

Conventions: axis-angle vectors ``r = theta * axis`` [rad] with a right-handed rotation about
``axis``; matrices act on column vectors (``p_world = R @ p_local``); quaternions are
``(w, x, y, z)`` with ``w >= 0`` after :func:`matrix_to_quat` / :func:`axis_angle_to_quat`.
All functions take arbitrary leading dimensions ``(...)``.
"""

from __future__ import annotations

import numpy as np

_SMALL = 1e-8  # [rad] below this angle the first-order Taylor forms are used


def axis_angle_to_matrix(r: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: (..., 3) axis-angle [rad] -> (..., 3, 3) rotation matrices.

    ``R = cos(t) I + sin(t) [k]x + (1 - cos(t)) k k^T`` written out entry by entry; below
    1e-8 rad the first-order form ``I + [r]x`` is used.
    """
    r = np.asarray(r, dtype=np.float64)
    theta = np.linalg.norm(r, axis=-1)  # (...)
    small = theta < _SMALL
    safe = np.where(small, 1.0, theta)
    x, y, z = r[..., 0] / safe, r[..., 1] / safe, r[..., 2] / safe
    s = np.where(small, 0.0, np.sin(theta))
    c = np.where(small, 1.0, np.cos(theta))
    C = 1.0 - c
    if np.any(small):  # first order: sin(t) k = r, 1 - cos(t) = 0
        x = np.where(small, r[..., 0], x)
        y = np.where(small, r[..., 1], y)
        z = np.where(small, r[..., 2], z)
        s = np.where(small, 1.0, s)
    R = np.empty((*r.shape[:-1], 3, 3))
    R[..., 0, 0] = c + C * x * x
    R[..., 0, 1] = C * x * y - s * z
    R[..., 0, 2] = C * x * z + s * y
    R[..., 1, 0] = C * y * x + s * z
    R[..., 1, 1] = c + C * y * y
    R[..., 1, 2] = C * y * z - s * x
    R[..., 2, 0] = C * z * x - s * y
    R[..., 2, 1] = C * z * y + s * x
    R[..., 2, 2] = c + C * z * z
    return R


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 4) unit quaternions (w, x, y, z), w >= 0.

    Uses the numerically stable largest-component branch (Shepperd's method).
    """
    R = np.asarray(R, dtype=np.float64)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    tr = m00 + m11 + m22
    cand = np.stack([tr, m00, m11, m22], axis=-1)  # (..., 4)
    choice = np.argmax(cand, axis=-1)
    q = np.empty((*R.shape[:-2], 4))
    # branch 0: w largest
    w0 = np.sqrt(np.maximum(1.0 + tr, 1e-300)) / 2
    q0 = np.stack(
        [w0, (R[..., 2, 1] - R[..., 1, 2]) / (4 * w0), (R[..., 0, 2] - R[..., 2, 0]) / (4 * w0),
         (R[..., 1, 0] - R[..., 0, 1]) / (4 * w0)], axis=-1)  # fmt: skip
    x1 = np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 1e-300)) / 2
    q1 = np.stack(
        [(R[..., 2, 1] - R[..., 1, 2]) / (4 * x1), x1, (R[..., 0, 1] + R[..., 1, 0]) / (4 * x1),
         (R[..., 0, 2] + R[..., 2, 0]) / (4 * x1)], axis=-1)  # fmt: skip
    y2 = np.sqrt(np.maximum(1.0 - m00 + m11 - m22, 1e-300)) / 2
    q2 = np.stack(
        [(R[..., 0, 2] - R[..., 2, 0]) / (4 * y2), (R[..., 0, 1] + R[..., 1, 0]) / (4 * y2), y2,
         (R[..., 1, 2] + R[..., 2, 1]) / (4 * y2)], axis=-1)  # fmt: skip
    z3 = np.sqrt(np.maximum(1.0 - m00 - m11 + m22, 1e-300)) / 2
    q3 = np.stack(
        [(R[..., 1, 0] - R[..., 0, 1]) / (4 * z3), (R[..., 0, 2] + R[..., 2, 0]) / (4 * z3),
         (R[..., 1, 2] + R[..., 2, 1]) / (4 * z3), z3], axis=-1)  # fmt: skip
    for i, qi in enumerate((q0, q1, q2, q3)):
        sel = choice == i
        q[sel] = qi[sel]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def axis_angle_to_quat(r: np.ndarray) -> np.ndarray:
    """(..., 3) axis-angle [rad] -> (..., 4) unit quaternions (w, x, y, z), w >= 0."""
    r = np.asarray(r, dtype=np.float64)
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    half = theta / 2
    # sin(theta/2)/theta -> 1/2 as theta -> 0
    scale = np.where(theta < _SMALL, 0.5 - theta**2 / 48, np.sin(half) / np.maximum(theta, _SMALL))
    q = np.concatenate([np.cos(half), r * scale], axis=-1)
    return np.where(q[..., :1] < 0, -q, q)


def quat_to_axis_angle(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (w, x, y, z) -> (..., 3) axis-angle with angle in [0, pi] [rad]."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    theta = 2 * np.arctan2(s, q[..., :1])
    scale = np.where(
        s < _SMALL, 2.0 / np.maximum(q[..., :1], _SMALL), theta / np.maximum(s, _SMALL)
    )
    return v * scale


def matrix_to_axis_angle(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 3) axis-angle, angle in [0, pi] [rad]."""
    return quat_to_axis_angle(matrix_to_quat(R))


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of (..., 4) quaternions (w, x, y, z)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    return np.stack([w, x, y, z], axis=-1)


def quat_slerp(q0: np.ndarray, q1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation along the shorter arc.

    Args:
        q0, q1: (..., 4) unit quaternions (w, x, y, z)
        t: (...) interpolation weights in [0, 1] (broadcast against the leading dims)
    Returns:
        (..., 4) unit quaternions.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)[..., None]
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)
    dot = np.abs(dot)
    omega = np.arccos(np.clip(dot, -1.0, 1.0))
    so = np.sin(omega)
    near = so < 1e-6
    w0 = np.where(near, 1.0 - t, np.sin((1.0 - t) * omega) / np.where(near, 1.0, so))
    w1 = np.where(near, t, np.sin(t * omega) / np.where(near, 1.0, so))
    q = w0 * q0 + w1 * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)
