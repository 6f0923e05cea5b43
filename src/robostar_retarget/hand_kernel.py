"""Compiled hand Gauss-Newton (numba), the same computation as ``HandRetargeter``'s numpy path.

Optional: when ``numba`` is not installed, :data:`AVAILABLE` is False and the numpy path is
used. ``tests/retarget/test_hand.py`` checks that both give the same joints and objective.
Per frame: forward kinematics of the 5 x 4 chain in the palm frame, the 57 weighted
residuals (15 PIP/DIP/tip points, 4 thumb-to-fingertip vectors) and one self-collision hinge
per checked pair (:mod:`robostar_retarget.hand_collision`) with their analytic Jacobian,
damped normal equations (20 x 20), a clipped step; frames are independent.
"""

from __future__ import annotations

import numpy as np

try:  # pragma: no cover - depends on the environment
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover
    numba = None
    AVAILABLE = False


MAX_DAMPING = 1e6  # a frame whose damping grows past this stops


def _normal_rate_py(axis: np.ndarray, origin: np.ndarray, p: np.ndarray, n: np.ndarray) -> float:
    """``n . (axis x (p - origin))``: how fast point ``p`` moves along ``n`` per rad of a
    revolute joint at ``origin`` about unit ``axis`` (all (3,), palm frame)."""
    d0, d1, d2 = p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]
    c0 = axis[1] * d2 - axis[2] * d1
    c1 = axis[2] * d0 - axis[0] * d2
    c2 = axis[0] * d1 - axis[1] * d0
    return c0 * n[0] + c1 * n[1] + c2 * n[2]


_normal_rate = (
    numba.njit(cache=True, fastmath=False)(_normal_rate_py) if AVAILABLE else _normal_rate_py
)


def _closest_params_py(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Parameters ``s, t`` in [0, 1] of the closest points of segments ``a`` and ``b`` (each
    (2, 3): start, end; positive length), as ``hand_collision.closest_parameters`` (Ericson,
    *Real-Time Collision Detection*, 2005, 5.1.9) for one pair."""
    a_ = 0.0
    e_ = 0.0
    f_ = 0.0
    c_ = 0.0
    b_ = 0.0
    for x in range(3):
        d1 = a[1, x] - a[0, x]
        d2 = b[1, x] - b[0, x]
        rr = a[0, x] - b[0, x]
        a_ += d1 * d1
        e_ += d2 * d2
        f_ += d2 * rr
        c_ += d1 * rr
        b_ += d1 * d2
    a_ = max(a_, 1e-18)
    e_ = max(e_, 1e-18)
    den = a_ * e_ - b_ * b_
    s_ = min(max((b_ * f_ - c_ * e_) / den, 0.0), 1.0) if den > 1e-14 else 0.0
    t_ = (b_ * s_ + f_) / e_
    if t_ < 0.0:
        s_ = min(max(-c_ / a_, 0.0), 1.0)
    elif t_ > 1.0:
        s_ = min(max((b_ - c_) / a_, 0.0), 1.0)
    return s_, min(max(t_, 0.0), 1.0)


_closest_params = (
    numba.njit(cache=True, fastmath=False)(_closest_params_py) if AVAILABLE else _closest_params_py
)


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
    lower: np.ndarray,  # (B, 20) per-frame bounds [rad]
    upper: np.ndarray,
    neutral: np.ndarray,  # (20,)
    w_pts: np.ndarray,  # (3,)
    neutral_w: float,
    temporal_w: float,
    damping: float,
    iterations: int,
    tolerance: float,  # stop a frame when a step lowers its objective by less (relative)
    pairs: np.ndarray,  # (P, 4) int [f, i, g, j]: segment i of finger f vs segment j of g
    palm_pts: np.ndarray,  # (Q, 2) int [f, i]: a point on segment i of finger f vs the palm
    palm_s: np.ndarray,  # (Q,) its position along the segment (0 start, 1 end)
    palm_c: np.ndarray,  # (3,) palm box centre [m]
    palm_R: np.ndarray,  # (3, 3) palm box axes (columns)
    palm_h: np.ndarray,  # (3,) palm box half sizes [m]
    radii: np.ndarray,  # (5, 4) phalanx capsule radius per finger and segment [m]
    margin: float,  # clearance kept [m]
    col_w: float,  # hinge weight [1/m]; 0: no self-collision rows
) -> tuple[np.ndarray, np.ndarray]:
    B = q_start.shape[0]
    P = pairs.shape[0] if col_w > 0.0 else 0
    Q = palm_pts.shape[0] if col_w > 0.0 else 0
    n_rows = 57 + P + Q
    hit_a = np.zeros((P, 3))  # closest point on the first segment
    hit_b = np.zeros((P, 3))  # ... on the second
    hit_n = np.zeros((P, 3))  # unit normal b -> a
    palm_p = np.zeros((Q, 3))
    palm_n = np.zeros((Q, 3))
    seg = np.zeros((5, 4, 2, 3))
    pl = np.zeros(3)
    cl = np.zeros(3)
    nl = np.zeros(3)
    q_out = q_start.copy()
    cost_out = np.zeros(B)
    reg = neutral_w + (temporal_w if has_prev else 0.0)  # the damping is lam, below
    q_acc = np.zeros(20)
    H_acc = np.zeros((20, 20))
    H_lm = np.zeros((20, 20))
    g_acc = np.zeros(20)
    origins = np.zeros((5, 4, 3))
    axes = np.zeros((5, 4, 3))
    pts = np.zeros((5, 3, 3))
    r = np.zeros(n_rows)
    J_tip = np.zeros((5, 3, 4))
    J = np.zeros((n_rows, 20))
    R = np.zeros((3, 3))
    Rb = np.zeros((3, 3))
    Rq = np.zeros((3, 3))
    for b in range(B):
        q = q_out[b].copy()
        cost_acc = np.inf
        lam = damping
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
            # self-collision hinges (robostar_retarget.hand_collision)
            for f in range(5):
                for i in range(4):
                    for x in range(3):
                        seg[f, i, 0, x] = origins[f, i, x]
                        seg[f, i, 1, x] = origins[f, i + 1, x] if i < 3 else pts[f, 2, x]
            for p_ in range(P):
                f, i, gg, j = pairs[p_, 0], pairs[p_, 1], pairs[p_, 2], pairs[p_, 3]
                # bounding spheres first: most pairs are far apart in any one pose
                dm = 0.0
                la = 0.0
                lb = 0.0
                for x in range(3):
                    dm += (
                        0.5 * (seg[f, i, 0, x] + seg[f, i, 1, x])
                        - 0.5 * (seg[gg, j, 0, x] + seg[gg, j, 1, x])
                    ) ** 2
                    la += (seg[f, i, 1, x] - seg[f, i, 0, x]) ** 2
                    lb += (seg[gg, j, 1, x] - seg[gg, j, 0, x]) ** 2
                reach = 0.5 * (np.sqrt(la) + np.sqrt(lb)) + radii[f, i] + radii[gg, j] + margin
                if dm > reach * reach:
                    r[57 + p_] = 0.0
                    continue
                s_, t_ = _closest_params(seg[f, i], seg[gg, j])
                dist = 0.0
                for x in range(3):
                    hit_a[p_, x] = seg[f, i, 0, x] + s_ * (seg[f, i, 1, x] - seg[f, i, 0, x])
                    hit_b[p_, x] = seg[gg, j, 0, x] + t_ * (seg[gg, j, 1, x] - seg[gg, j, 0, x])
                    dist += (hit_a[p_, x] - hit_b[p_, x]) ** 2
                dist = np.sqrt(dist)
                for x in range(3):
                    hit_n[p_, x] = (hit_a[p_, x] - hit_b[p_, x]) / max(dist, 1e-12)
                clr = dist - radii[f, i] - radii[gg, j]
                r[57 + p_] = col_w * (margin - clr) if clr < margin else 0.0
                cost += r[57 + p_] * r[57 + p_]
            for p_ in range(Q):
                f, i, sq = palm_pts[p_, 0], palm_pts[p_, 1], palm_s[p_]
                for x in range(3):
                    palm_p[p_, x] = (1.0 - sq) * seg[f, i, 0, x] + sq * seg[f, i, 1, x]
                for x in range(3):  # into the box frame
                    pl[x] = 0.0
                    for y in range(3):
                        pl[x] += palm_R[y, x] * (palm_p[p_, y] - palm_c[y])
                out = 0.0
                for x in range(3):
                    cl[x] = min(max(pl[x], -palm_h[x]), palm_h[x])
                    out += (pl[x] - cl[x]) ** 2
                out = np.sqrt(out)
                if out > 1e-12:
                    dbox = out
                    for x in range(3):
                        nl[x] = (pl[x] - cl[x]) / out
                else:
                    kmin = 0
                    for x in range(1, 3):
                        if palm_h[x] - abs(pl[x]) < palm_h[kmin] - abs(pl[kmin]):
                            kmin = x
                    dbox = -(palm_h[kmin] - abs(pl[kmin]))
                    for x in range(3):
                        nl[x] = 0.0
                    nl[kmin] = 1.0 if pl[kmin] >= 0.0 else -1.0
                for x in range(3):
                    palm_n[p_, x] = (
                        palm_R[x, 0] * nl[0] + palm_R[x, 1] * nl[1] + palm_R[x, 2] * nl[2]
                    )
                clr = dbox - radii[f, i]
                row = 57 + P + p_
                r[row] = col_w * (margin - clr) if clr < margin else 0.0
                cost += r[row] * r[row]
            for j in range(20):
                d = q[j] - neutral[j]
                cost += neutral_w * d * d
                if has_prev:
                    d = q[j] - prev[b, j]
                    cost += temporal_w * d * d
            if cost <= cost_acc:  # Levenberg-Marquardt: keep a step only if it helps
                gain = cost_acc - cost
                cost_acc = cost
                for j in range(20):
                    q_acc[j] = q[j]
                accepted = True
                if it > 0:
                    lam = max(damping, 0.5 * lam)
                    if gain <= tolerance * cost:
                        break  # converged
            else:
                accepted = False
                lam *= 10.0
                if lam > MAX_DAMPING:
                    break  # no step helps: a local minimum within the bounds
            if it == iterations:
                break
            if cost_acc == 0.0:
                break  # every residual and term is zero: so is the step (a clear pose to keep)
            if accepted:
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
                            if m == 2:  # the fingertip, unweighted, for the pinch rows
                                J_tip[f, 0, k] = c0
                                J_tip[f, 1, k] = c1
                                J_tip[f, 2, k] = c2
                for f in range(1, 5):
                    w = w_pinch[b, f - 1]
                    for i in range(3):
                        row = 45 + (f - 1) * 3 + i
                        for k in range(4):
                            J[row, 4 * f + k] = J_tip[f, i, k] * w
                            J[row, k] = -J_tip[0, i, k] * w
                for p_ in range(P):
                    if r[57 + p_] == 0.0:
                        continue
                    for side in range(2):
                        ff = pairs[p_, 2 * side]
                        ii = pairs[p_, 2 * side + 1]
                        sign = -col_w if side == 0 else col_w  # d(residual) = -w d(clearance)
                        hit = hit_a[p_] if side == 0 else hit_b[p_]
                        for k in range(ii + 1):
                            rate = _normal_rate(axes[ff, k], origins[ff, k], hit, hit_n[p_])
                            J[57 + p_, 4 * ff + k] += sign * rate
                for p_ in range(Q):
                    row = 57 + P + p_
                    if r[row] == 0.0:
                        continue
                    ff, ii = palm_pts[p_, 0], palm_pts[p_, 1]
                    for k in range(ii + 1):
                        rate = _normal_rate(axes[ff, k], origins[ff, k], palm_p[p_], palm_n[p_])
                        J[row, 4 * ff + k] = -col_w * rate
                # the 57 target rows, then only the active hinge rows (most are zero)
                H = J[:57].T @ J[:57]
                g = J[:57].T @ r[:57]
                for row in range(57, n_rows):
                    if r[row] == 0.0:
                        continue
                    for j in range(20):
                        Jj = J[row, j]
                        if Jj == 0.0:
                            continue
                        g[j] += Jj * r[row]
                        for k in range(20):
                            H[j, k] += Jj * J[row, k]
                for j in range(20):
                    H[j, j] += reg
                    g[j] += neutral_w * (q[j] - neutral[j])
                    if has_prev:
                        g[j] += temporal_w * (q[j] - prev[b, j])
                for j in range(20):
                    for k in range(20):
                        H_acc[j, k] = H[j, k]
                    g_acc[j] = g[j]
            for j in range(20):
                for k in range(20):
                    H_lm[j, k] = H_acc[j, k]
                H_lm[j, j] += lam
            dq = np.linalg.solve(H_lm, g_acc)
            for j in range(20):
                v = q_acc[j] - dq[j]
                q[j] = min(max(v, lower[b, j]), upper[b, j])
        q_out[b] = q_acc
        cost_out[b] = cost_acc
    return q_out, cost_out


gauss_newton = (
    numba.njit(cache=True, fastmath=False)(_gauss_newton_py) if AVAILABLE else _gauss_newton_py
)


def _forward_py(
    q: np.ndarray,  # (B, 5, 4) joint angles [rad]
    pos: np.ndarray,  # (5, 4, 3) body offsets
    rot: np.ndarray,  # (5, 4, 3, 3) body rotations
    axis: np.ndarray,  # (5, 4, 3) unit joint axes (local)
    tip: np.ndarray,  # (5, 3) tip offsets in link4
    points: np.ndarray,  # out (B, 5, 4, 3): base, link3 origin, link4 origin, tip
    origins: np.ndarray,  # out (B, 5, 4, 3) joint origins
    axes: np.ndarray,  # out (B, 5, 4, 3) joint axes (palm frame)
) -> None:
    """``HandModel.forward`` per frame: the same chain (origin += R pos; R_b = R rot; axis =
    R_b a; R = R_b Rodrigues(a, q)), written into the output arrays."""
    B = q.shape[0]
    R = np.zeros((3, 3))
    Rb = np.zeros((3, 3))
    Rq = np.zeros((3, 3))
    o = np.zeros(3)
    for b in range(B):
        for f in range(5):
            for i in range(3):
                o[i] = 0.0
                for j in range(3):
                    R[i, j] = 1.0 if i == j else 0.0
            for k in range(4):
                for i in range(3):
                    o[i] += R[i, 0] * pos[f, k, 0] + R[i, 1] * pos[f, k, 1] + R[i, 2] * pos[f, k, 2]
                for i in range(3):
                    for j in range(3):
                        Rb[i, j] = (
                            R[i, 0] * rot[f, k, 0, j]
                            + R[i, 1] * rot[f, k, 1, j]
                            + R[i, 2] * rot[f, k, 2, j]
                        )
                a0, a1, a2 = axis[f, k, 0], axis[f, k, 1], axis[f, k, 2]
                for i in range(3):
                    origins[b, f, k, i] = o[i]
                    axes[b, f, k, i] = Rb[i, 0] * a0 + Rb[i, 1] * a1 + Rb[i, 2] * a2
                s, c = np.sin(q[b, f, k]), np.cos(q[b, f, k])
                t = 1.0 - c
                # Rodrigues: I + s K + (1 - c) K^2, K = [a]x
                Rq[0, 0] = 1.0 + t * (-a2 * a2 - a1 * a1)
                Rq[0, 1] = -s * a2 + t * a0 * a1
                Rq[0, 2] = s * a1 + t * a0 * a2
                Rq[1, 0] = s * a2 + t * a0 * a1
                Rq[1, 1] = 1.0 + t * (-a2 * a2 - a0 * a0)
                Rq[1, 2] = -s * a0 + t * a1 * a2
                Rq[2, 0] = -s * a1 + t * a0 * a2
                Rq[2, 1] = s * a0 + t * a1 * a2
                Rq[2, 2] = 1.0 + t * (-a1 * a1 - a0 * a0)
                for i in range(3):
                    for j in range(3):
                        R[i, j] = Rb[i, 0] * Rq[0, j] + Rb[i, 1] * Rq[1, j] + Rb[i, 2] * Rq[2, j]
            for i in range(3):
                points[b, f, 0, i] = origins[b, f, 0, i]
                points[b, f, 1, i] = origins[b, f, 2, i]
                points[b, f, 2, i] = origins[b, f, 3, i]
                points[b, f, 3, i] = (
                    o[i] + R[i, 0] * tip[f, 0] + R[i, 1] * tip[f, 1] + R[i, 2] * tip[f, 2]
                )


forward = numba.njit(cache=True, fastmath=False)(_forward_py) if AVAILABLE else _forward_py


def _min_clearance_py(
    seg: np.ndarray,  # (B, 5, 4, 2, 3) phalanx segment end points [m] (hand_collision.segments)
    pairs: np.ndarray,  # (P, 4) int [f, i, g, j]
    palm_pts: np.ndarray,  # (Q, 2) int [f, i]
    palm_s: np.ndarray,  # (Q,)
    palm_c: np.ndarray,  # (3,)
    palm_R: np.ndarray,  # (3, 3) box axes (columns)
    palm_h: np.ndarray,  # (3,)
    radii: np.ndarray,  # (5, 4)
    out: np.ndarray,  # out (B,) smallest clearance [m] (inf with no pair or point)
) -> None:
    """``HandCollisionModel.clearances`` reduced to its minimum per pose: the same segment
    distance (Ericson 2005) and signed palm-box distance, without the (B, P) arrays."""
    B = seg.shape[0]
    pl = np.zeros(3)
    for b in range(B):
        best = np.inf
        for p_ in range(pairs.shape[0]):
            f, i, g, j = pairs[p_, 0], pairs[p_, 1], pairs[p_, 2], pairs[p_, 3]
            s_, t_ = _closest_params(seg[b, f, i], seg[b, g, j])
            dist = 0.0
            for x in range(3):
                pa = seg[b, f, i, 0, x] + s_ * (seg[b, f, i, 1, x] - seg[b, f, i, 0, x])
                pb = seg[b, g, j, 0, x] + t_ * (seg[b, g, j, 1, x] - seg[b, g, j, 0, x])
                dist += (pa - pb) ** 2
            clr = np.sqrt(dist) - radii[f, i] - radii[g, j]
            if clr < best:
                best = clr
        for p_ in range(palm_pts.shape[0]):
            f, i, sq = palm_pts[p_, 0], palm_pts[p_, 1], palm_s[p_]
            for x in range(3):
                pl[x] = 0.0
            for y in range(3):
                py = (1.0 - sq) * seg[b, f, i, 0, y] + sq * seg[b, f, i, 1, y] - palm_c[y]
                for x in range(3):
                    pl[x] += palm_R[y, x] * py
            outside = 0.0
            depth = np.inf
            for x in range(3):
                cl = min(max(pl[x], -palm_h[x]), palm_h[x])
                outside += (pl[x] - cl) ** 2
                depth = min(depth, palm_h[x] - abs(pl[x]))
            outside = np.sqrt(outside)
            d = outside if outside > 1e-12 else -depth
            clr = d - radii[f, i]
            if clr < best:
                best = clr
        out[b] = best


min_clearance = (
    numba.njit(cache=True, fastmath=False)(_min_clearance_py) if AVAILABLE else _min_clearance_py
)
