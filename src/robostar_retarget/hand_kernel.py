"""Compiled hand Gauss-Newton (numba), the same computation as ``HandRetargeter``'s numpy path.

Optional: when ``numba`` is not installed, :data:`AVAILABLE` is False and the numpy path is
used. ``tests/retarget/test_hand.py`` checks that both give the same joints and objective.
Per frame: forward kinematics of the 5 x 4 chain in the palm frame, the 57 weighted
residuals (15 PIP/DIP/tip points, 4 thumb-to-fingertip vectors) with their analytic
Jacobian, damped normal equations (20 x 20), a clipped step; frames are independent.
"""

from __future__ import annotations

import numpy as np

try:  # pragma: no cover - depends on the environment
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover
    numba = None
    AVAILABLE = False


def _gauss_newton_py(
    targets: np.ndarray,  # (B, 5, 3, 3) point targets (link3, link4, tip) [m]
    pinch: np.ndarray,  # (B, 4, 3) thumb-to-fingertip target vectors [m]
    w_pinch: np.ndarray,  # (B, 4)
    q_start: np.ndarray,  # (B, 20) [rad]
    prev: np.ndarray,  # (B, 20) [rad] (ignored unless has_prev)
    has_prev: bool,
    pos: np.ndarray,  # (5, 4, 3) body offsets
    rot: np.ndarray,  # (5, 4, 3, 3) body rotations
    axis: np.ndarray,  # (5, 4, 3) unit joint axes (local)
    tip: np.ndarray,  # (5, 3) tip offsets in link4
    lower: np.ndarray,
    upper: np.ndarray,
    neutral: np.ndarray,  # (20,)
    w_pts: np.ndarray,  # (3,)
    neutral_w: float,
    temporal_w: float,
    damping: float,
    iterations: int,
) -> tuple[np.ndarray, np.ndarray]:
    B = q_start.shape[0]
    q_out = q_start.copy()
    cost_out = np.zeros(B)
    reg = damping + neutral_w + (temporal_w if has_prev else 0.0)
    origins = np.zeros((5, 4, 3))
    axes = np.zeros((5, 4, 3))
    pts = np.zeros((5, 3, 3))
    r = np.zeros(57)
    J = np.zeros((57, 20))
    R = np.zeros((3, 3))
    Rb = np.zeros((3, 3))
    Rq = np.zeros((3, 3))
    for b in range(B):
        q = q_out[b].copy()
        for it in range(iterations + 1):
            # forward kinematics
            for f in range(5):
                for i in range(3):
                    for j in range(3):
                        R[i, j] = 1.0 if i == j else 0.0
                o0, o1, o2 = 0.0, 0.0, 0.0
                for k in range(4):
                    p = pos[f, k]
                    o0 += R[0, 0] * p[0] + R[0, 1] * p[1] + R[0, 2] * p[2]
                    o1 += R[1, 0] * p[0] + R[1, 1] * p[1] + R[1, 2] * p[2]
                    o2 += R[2, 0] * p[0] + R[2, 1] * p[1] + R[2, 2] * p[2]
                    origins[f, k, 0], origins[f, k, 1], origins[f, k, 2] = o0, o1, o2
                    for i in range(3):
                        for j in range(3):
                            Rb[i, j] = (
                                R[i, 0] * rot[f, k, 0, j]
                                + R[i, 1] * rot[f, k, 1, j]
                                + R[i, 2] * rot[f, k, 2, j]
                            )
                    a = axis[f, k]
                    for i in range(3):
                        axes[f, k, i] = Rb[i, 0] * a[0] + Rb[i, 1] * a[1] + Rb[i, 2] * a[2]
                    th = q[4 * f + k]
                    s, c = np.sin(th), np.cos(th)
                    t = 1.0 - c
                    Rq[0, 0] = c + a[0] * a[0] * t
                    Rq[0, 1] = a[0] * a[1] * t - a[2] * s
                    Rq[0, 2] = a[0] * a[2] * t + a[1] * s
                    Rq[1, 0] = a[1] * a[0] * t + a[2] * s
                    Rq[1, 1] = c + a[1] * a[1] * t
                    Rq[1, 2] = a[1] * a[2] * t - a[0] * s
                    Rq[2, 0] = a[2] * a[0] * t - a[1] * s
                    Rq[2, 1] = a[2] * a[1] * t + a[0] * s
                    Rq[2, 2] = c + a[2] * a[2] * t
                    for i in range(3):
                        for j in range(3):
                            R[i, j] = (
                                Rb[i, 0] * Rq[0, j] + Rb[i, 1] * Rq[1, j] + Rb[i, 2] * Rq[2, j]
                            )
                tp = tip[f]
                for i in range(3):
                    pts[f, 0, i] = origins[f, 2, i]
                    pts[f, 1, i] = origins[f, 3, i]
                pts[f, 2, 0] = o0 + R[0, 0] * tp[0] + R[0, 1] * tp[1] + R[0, 2] * tp[2]
                pts[f, 2, 1] = o1 + R[1, 0] * tp[0] + R[1, 1] * tp[1] + R[1, 2] * tp[2]
                pts[f, 2, 2] = o2 + R[2, 0] * tp[0] + R[2, 1] * tp[1] + R[2, 2] * tp[2]
            # residuals and cost
            J[:, :] = 0.0
            cost = 0.0
            for f in range(5):
                for m in range(3):
                    for i in range(3):
                        row = f * 9 + m * 3 + i
                        r[row] = (pts[f, m, i] - targets[b, f, m, i]) * w_pts[m]
                        cost += r[row] * r[row]
            for f in range(1, 5):
                w = w_pinch[b, f - 1]
                for i in range(3):
                    row = 45 + (f - 1) * 3 + i
                    r[row] = (pts[f, 2, i] - pts[0, 2, i] - pinch[b, f - 1, i]) * w
                    cost += r[row] * r[row]
            for j in range(20):
                d = q[j] - neutral[j]
                cost += neutral_w * d * d
                if has_prev:
                    d = q[j] - prev[b, j]
                    cost += temporal_w * d * d
            if it == iterations:
                cost_out[b] = cost
                break
            # Jacobian: point m of finger f depends on joints k < m + 2 of that finger
            for f in range(5):
                for m in range(3):
                    for k in range(m + 2):
                        ax = axes[f, k]
                        d0 = pts[f, m, 0] - origins[f, k, 0]
                        d1 = pts[f, m, 1] - origins[f, k, 1]
                        d2 = pts[f, m, 2] - origins[f, k, 2]
                        c0 = ax[1] * d2 - ax[2] * d1
                        c1 = ax[2] * d0 - ax[0] * d2
                        c2 = ax[0] * d1 - ax[1] * d0
                        col = 4 * f + k
                        row = f * 9 + m * 3
                        J[row, col] = c0 * w_pts[m]
                        J[row + 1, col] = c1 * w_pts[m]
                        J[row + 2, col] = c2 * w_pts[m]
            for f in range(1, 5):
                w = w_pinch[b, f - 1] / w_pts[2]
                for i in range(3):
                    row = 45 + (f - 1) * 3 + i
                    tip_row_f = f * 9 + 6 + i
                    tip_row_0 = 0 * 9 + 6 + i
                    for k in range(4):
                        J[row, 4 * f + k] = J[tip_row_f, 4 * f + k] * w
                        J[row, k] = -J[tip_row_0, k] * w
            H = J.T @ J
            g = J.T @ r
            for j in range(20):
                H[j, j] += reg
                g[j] += neutral_w * (q[j] - neutral[j])
                if has_prev:
                    g[j] += temporal_w * (q[j] - prev[b, j])
            dq = np.linalg.solve(H, g)
            for j in range(20):
                v = q[j] - dq[j]
                q[j] = min(max(v, lower[j]), upper[j])
        q_out[b] = q
    return q_out, cost_out


gauss_newton = (
    numba.njit(cache=True, fastmath=False)(_gauss_newton_py) if AVAILABLE else _gauss_newton_py
)
