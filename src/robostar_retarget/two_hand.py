"""Collision avoidance between the two hands in the arm QP: the simulator's own geometry.

The arm QP (:mod:`robostar_retarget.arm`) moves the waist and arms; the fingers are given
(the hand retargeter solves them first). Against the torso a hand is represented by two boxes
over its fingers (:meth:`ArmIK.set_hand_envelope`), which is cheap and conservative. *Between
the two arms* the boxes are too conservative: on the first 30 validation sentences, streamed,
the QP saw the two hands' boxes within its 1 cm margin in 12 % of the frames while the
simulator's collision capsules were a median 33 mm apart (the boxes bound curled and spread
fingers alike); where the QP could not push the boxes apart in time, the real phalanges ended
up to 11.8 mm inside each other.

This limit checks what the simulator collides, in the same QP form as mink's
CollisionAvoidanceLimit (with the bound on the displacement, see
:class:`~robostar_retarget.arm.DisplacementCollisionLimit`):

- each hand is given as capsules in its palm frame [m] (``{side}_palm_link``,
  :meth:`TwoHandLimit.set_hand`): the phalanx segments of
  :func:`~robostar_retarget.hand_collision.segments` with their radii, usually of two poses
  (the last one sent and this frame's: the fingers move between them), each tagged with a
  ``part`` (the retargeter's: one finger in one pose);
- they are checked against the other hand's phalanges, its palm box (at ``PALM_SAMPLES``
  points along a phalanx: sphere-box distance minus the radius, as
  :mod:`robostar_retarget.hand_collision` does within one hand) and the other arm's collision
  capsules below the shoulder (each a part of its own, on its own body); link against link,
  link against palm and palm against palm stay with mink's geom pairs (all real geoms);
- of every pair of parts only the closest pair within ``detection_distance`` becomes a row,
  as mink makes one row per geom pair: ``-n^T (J_R(p_R) - J_L(p_L)) dq <= max(gain (d -
  d_min), -max_separation)`` with ``d`` the clearance, ``p_L``, ``p_R`` the closest points and
  ``n`` the unit vector from ``p_L`` to ``p_R``;
- after :meth:`TwoHandLimit.set_start` (the frame's starting configuration) the same rows also
  hold at the middle of the straight path from there (half the Jacobian), and a frame may
  close at most ``approach_gain`` of each pair's gap: the hands slow down as they near each
  other.
"""

from __future__ import annotations

from typing import Final

import mink
import mujoco
import numpy as np

from robostar_retarget.hand_kernel import AVAILABLE, _closest_params, numba
from robostar_retarget.robot import SIDES

PALM_SAMPLES: Final = (0.0, 0.5, 1.0)  # positions along a segment checked against a palm box
N_PARTS: Final = 20  # default: every phalanx (5 fingers x 4 segments) is a part


def _point_box(
    p: np.ndarray, c: np.ndarray, R: np.ndarray, h: np.ndarray, out_c: np.ndarray
) -> tuple[float, int]:
    """Signed distance [m] of point ``p`` (world) to the box (centre ``c``, axes the columns
    of ``R``, half sizes ``h``); writes the box point nearest ``p`` into ``out_c``. Returns
    ``(distance, axis)``: ``axis`` -1 outside, else the axis of the nearest face (inside)."""
    loc = np.zeros(3)
    for x in range(3):
        acc = 0.0
        for y in range(3):
            acc += R[y, x] * (p[y] - c[y])
        loc[x] = acc
    outside = 0.0
    depth = np.inf
    k = 0
    cl = np.zeros(3)
    for x in range(3):
        cl[x] = min(max(loc[x], -h[x]), h[x])
        outside += (loc[x] - cl[x]) ** 2
        dx = h[x] - abs(loc[x])
        if dx < depth:
            depth, k = dx, x
    outside = np.sqrt(outside)
    axis = -1
    if outside <= 1e-12:  # inside: the nearest face point
        cl[k] = h[k] if loc[k] >= 0 else -h[k]
        axis = k
    for y in range(3):
        acc = c[y]
        for x in range(3):
            acc += R[y, x] * cl[x]
        out_c[y] = acc
    return (outside if axis < 0 else -depth), axis


def _closest_parts_py(
    seg_b: np.ndarray,  # (N, 2, 3) left capsule axes, each in its body's frame [m]
    rad_l: np.ndarray,  # (N,) radii [m]
    part_l: np.ndarray,  # (N,) int part 0..P-1
    body_l: np.ndarray,  # (N,) int index into R_l / x_l
    link_l: np.ndarray,  # (N,) bool: an arm link (not a phalanx)
    seg_br: np.ndarray,
    rad_r: np.ndarray,
    part_r: np.ndarray,
    body_r: np.ndarray,
    link_r: np.ndarray,
    box_pl: np.ndarray,  # (5, 3) palm box: centre, rotation's 3 rows, half sizes (palm frame)
    box_pr: np.ndarray,
    R_l: np.ndarray,  # (B, 3, 3) rotations of the left bodies (world from body); 0: the palm
    x_l: np.ndarray,  # (B, 3) their origins [m, world]
    R_r: np.ndarray,
    x_r: np.ndarray,
    samples: np.ndarray,  # (S,) positions along a phalanx checked against a palm
    dmax: float,  # pairs further apart than this [m] need not be found
    out_d: np.ndarray,  # out (P+1, P+1) clearance of the closest pair per part pair (inf: none)
    out_pl: np.ndarray,  # out (P+1, P+1, 3) its point on the left side [m, world]
    out_pr: np.ndarray,  # out (P+1, P+1, 3) its point on the right side
    out_n: np.ndarray,  # out (P+1, P+1, 3) unit vector from the left point to the right one
    out_bl: np.ndarray,  # out (P+1, P+1) int body index of the left point
    out_br: np.ndarray,  # out (P+1, P+1) int body index of the right point
) -> None:
    """Closest pair per (left part, right part) within ``dmax``; part P is the palm box. Arm
    links are checked against the other side's phalanges only (link-link, link-palm and
    palm-palm are the arm QP's MuJoCo pairs). A pair whose bounding spheres are further apart
    than ``dmax`` and than the best pair of its parts so far is skipped."""
    n_l, n_r = seg_b.shape[0], seg_br.shape[0]
    seg_l, seg_r = np.empty_like(seg_b), np.empty_like(seg_br)
    for seg, src, body, R, x, n in ((seg_l, seg_b, body_l, R_l, x_l, n_l),
                                     (seg_r, seg_br, body_r, R_r, x_r, n_r)):  # fmt: skip
        for i in range(n):
            k = body[i]
            for e in range(2):
                for y in range(3):
                    acc = x[k, y]
                    for c in range(3):
                        acc += R[k, y, c] * src[i, e, c]
                    seg[i, e, y] = acc
    boxes = np.empty((2, 5, 3))
    for side in range(2):
        box, R, x = (box_pl, R_l[0], x_l[0]) if side == 0 else (box_pr, R_r[0], x_r[0])
        for y in range(3):
            acc = x[y]
            for c in range(3):
                acc += R[y, c] * box[0, c]
            boxes[side, 0, y] = acc
        for a in range(3):  # row a of (R Rb)^T: R times column a of Rb
            for y in range(3):
                acc = 0.0
                for c in range(3):
                    acc += R[y, c] * box[1 + a, c]
                boxes[side, 1 + a, y] = acc
        boxes[side, 4] = box[4]
    out_d[:] = np.inf
    palm = out_d.shape[0] - 1
    diff = np.zeros(3)
    cbox = np.zeros(3)
    p = np.zeros(3)
    c_l, c_r = np.empty((n_l, 3)), np.empty((n_r, 3))
    b_l, b_r = np.empty(n_l), np.empty(n_r)  # bounding sphere radii
    for seg, c, bnd, rad, n in ((seg_l, c_l, b_l, rad_l, n_l), (seg_r, c_r, b_r, rad_r, n_r)):
        for i in range(n):
            h2 = 0.0
            for x in range(3):
                c[i, x] = 0.5 * (seg[i, 0, x] + seg[i, 1, x])
                h2 += (0.5 * (seg[i, 1, x] - seg[i, 0, x])) ** 2
            bnd[i] = np.sqrt(h2) + rad[i]
    for i in range(n_l):
        for j in range(n_r):
            if link_l[i] and link_r[j]:
                continue
            fl, fr = part_l[i], part_r[j]
            cc = 0.0
            for x in range(3):
                cc += (c_l[i, x] - c_r[j, x]) ** 2
            if np.sqrt(cc) - b_l[i] - b_r[j] >= min(dmax, out_d[fl, fr]):
                continue
            s_, t_ = _closest_params(seg_l[i], seg_r[j])
            dist = 0.0
            for x in range(3):
                a = seg_l[i, 0, x] + s_ * (seg_l[i, 1, x] - seg_l[i, 0, x])
                b = seg_r[j, 0, x] + t_ * (seg_r[j, 1, x] - seg_r[j, 0, x])
                diff[x] = b - a
                dist += diff[x] ** 2
            dist = np.sqrt(dist)
            d = dist - rad_l[i] - rad_r[j]
            if d < out_d[fl, fr] and dist > 1e-9:
                out_d[fl, fr] = d
                out_bl[fl, fr], out_br[fl, fr] = body_l[i], body_r[j]
                for x in range(3):
                    out_pl[fl, fr, x] = seg_l[i, 0, x] + s_ * (seg_l[i, 1, x] - seg_l[i, 0, x])
                    out_pr[fl, fr, x] = seg_r[j, 0, x] + t_ * (seg_r[j, 1, x] - seg_r[j, 0, x])
                    out_n[fl, fr, x] = diff[x] / dist
    # a phalanx of one hand against the other hand's palm box
    for side in range(2):
        seg = seg_l if side == 0 else seg_r
        rad = rad_l if side == 0 else rad_r
        part = part_l if side == 0 else part_r
        link = link_l if side == 0 else link_r
        body = body_l if side == 0 else body_r
        box = boxes[1] if side == 0 else boxes[0]
        R = box[1:4].T.copy()  # columns are the box axes
        box_bound = np.sqrt(box[4, 0] ** 2 + box[4, 1] ** 2 + box[4, 2] ** 2)
        for i in range(seg.shape[0]):
            if link[i]:
                continue
            fl, fr = (part[i], palm) if side == 0 else (palm, part[i])
            for sq in samples:
                cc = 0.0
                for x in range(3):
                    p[x] = (1.0 - sq) * seg[i, 0, x] + sq * seg[i, 1, x]
                    cc += (p[x] - box[0, x]) ** 2
                if np.sqrt(cc) - box_bound - rad[i] >= min(dmax, out_d[fl, fr]):
                    continue
                sd, axis = _point_box(p, box[0], R, box[4], cbox)
                d = sd - rad[i]
                if d >= out_d[fl, fr]:
                    continue
                # n: outward box normal (from the box to the point), then left -> right
                norm = 0.0
                for x in range(3):
                    diff[x] = p[x] - cbox[x]
                    norm += diff[x] ** 2
                norm = np.sqrt(norm)
                if axis >= 0 or norm < 1e-12:  # inside or on the surface: the face normal
                    k = max(axis, 0)
                    loc_k = 0.0
                    for y in range(3):
                        loc_k += R[y, k] * (p[y] - box[0, y])
                    sgn = -1.0 if loc_k < 0 else 1.0
                    for x in range(3):
                        diff[x] = sgn * R[x, k]
                    norm = 1.0
                out_d[fl, fr] = d
                flip = -1.0 if side == 0 else 1.0  # side 0: point on the left, box on the right
                if side == 0:
                    out_bl[fl, fr], out_br[fl, fr] = body[i], 0
                else:
                    out_bl[fl, fr], out_br[fl, fr] = 0, body[i]
                for x in range(3):
                    out_n[fl, fr, x] = flip * diff[x] / norm
                    if side == 0:
                        out_pl[fl, fr, x], out_pr[fl, fr, x] = p[x], cbox[x]
                    else:
                        out_pl[fl, fr, x], out_pr[fl, fr, x] = cbox[x], p[x]


if AVAILABLE:
    _point_box = numba.njit(cache=True, fastmath=False)(_point_box)
    closest_parts = numba.njit(cache=True, fastmath=False)(_closest_parts_py)
else:  # pragma: no cover
    closest_parts = _closest_parts_py


def _arm_capsules(model: mujoco.MjModel, side: str, palm: int) -> list[int]:
    """The collision capsules of ``side``'s arm below its shoulder, the hand excluded."""
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_shoulder_yaw_link")
    out = []
    for g in range(model.ngeom):
        if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE or not (
            model.geom_contype[g] or model.geom_conaffinity[g]
        ):
            continue
        b, chain = int(model.geom_bodyid[g]), set()
        while b > 0:
            chain.add(b)
            b = int(model.body_parentid[b])
        if root in chain and palm not in chain:
            out.append(g)
    return out


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (P, 3) arrays (np.cross without its axis handling)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


class TwoHandLimit(mink.Limit):
    """One hand's phalanges against the other hand and arm (module docstring).

    Until both hands are given (:meth:`set_hand`) it adds no rows.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        minimum_distance: float = 0.01,
        detection_distance: float = 0.12,
        gain: float = 0.85,
        max_separation: float = 0.01,
        n_parts: int = N_PARTS,
        sweep: bool = True,
        approach_gain: float = 0.5,
        arm_links: bool = True,
    ) -> None:
        """Args:
        model: the QP model; it must hold ``left_palm_link`` and ``right_palm_link`` with
            one collision box each.
        minimum_distance: clearance kept between the hands [m].
        detection_distance: clearance below which a pair becomes a row [m].
        gain: fraction of the gap above ``minimum_distance`` one QP step may close.
        max_separation: most a pair closer than ``minimum_distance`` must separate per
            step [m] (keeps the QP feasible within its trust region).
        n_parts: how many parts a hand's capsules are tagged with (:meth:`set_hand`); each
            pair of parts of the two sides gives at most one row.
        sweep: check the middle of each step's path too (:meth:`set_start`).
        approach_gain: after :meth:`set_start`, the most of a pair's gap above
            ``minimum_distance`` one frame (all its QP steps together) may close: the hands
            slow down as they near each other (1: no such bound).
        arm_links: check the phalanges against the other arm's capsules (wrist, forearm,
            upper arm) too, each a part of its own.
        """
        self.model = model
        self.minimum_distance = float(minimum_distance)
        self.detection_distance = float(detection_distance)
        self.gain = float(gain)
        self.max_separation = float(max_separation)
        self.n_parts = int(n_parts)
        self.bodies: dict[str, list[int]] = {}  # per side: the palm, then the link bodies
        self._boxes: dict[str, np.ndarray] = {}  # palm box (5, 3), palm frame
        self._links: dict[str, tuple[np.ndarray, ...]] = {}  # seg, radii, body index
        for side in SIDES:
            palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{side}_palm_link")
            box = [
                g
                for g in range(model.ngeom)
                if palm >= 0
                and model.geom_bodyid[g] == palm
                and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
                and (model.geom_contype[g] or model.geom_conaffinity[g])
                and not model.geom(g).name.endswith("_ik_proxy")
            ]
            if palm < 0 or not box:
                raise ValueError(f"the QP model has no {side}_palm_link with a collision box")
            mat = np.empty(9)
            mujoco.mju_quat2Mat(mat, model.geom_quat[box[0]])
            self._boxes[side] = np.concatenate(
                [model.geom_pos[box[0]][None], mat.reshape(3, 3).T, model.geom_size[box[0]][None]]
            )
            self.bodies[side] = [palm]
            segs, radii, index = [], [], []
            if arm_links:
                for g in _arm_capsules(model, side, palm):
                    b = int(model.geom_bodyid[g])
                    if b not in self.bodies[side]:
                        self.bodies[side].append(b)
                    mujoco.mju_quat2Mat(mat, model.geom_quat[g])
                    axis = mat.reshape(3, 3)[:, 2] * model.geom_size[g, 1]
                    pos = model.geom_pos[g]
                    segs.append(np.stack([pos - axis, pos + axis]))
                    radii.append(float(model.geom_size[g, 0]))
                    index.append(self.bodies[side].index(b))
            self._links[side] = (
                np.array(segs, dtype=float).reshape(-1, 2, 3),
                np.array(radii, dtype=float),
                np.array(index, dtype=np.int64),
            )
        self.n_links = max(len(v[1]) for v in self._links.values())
        size = self.n_parts + self.n_links + 1  # fingers' parts, link parts, the palm
        self._hands: dict[str, tuple[np.ndarray, ...]] = {}
        self._primary: dict[str, tuple[np.ndarray, ...]] = {}
        self._samples = np.array(PALM_SAMPLES)
        self._d = np.empty((size, size))
        self._pl = np.empty((size, size, 3))
        self._pr = np.empty_like(self._pl)
        self._n = np.empty_like(self._pl)
        self._bl = np.zeros((size, size), dtype=np.int64)
        self._br = np.zeros((size, size), dtype=np.int64)
        self.sweep = bool(sweep)
        self.approach_gain = float(approach_gain)
        self._start: np.ndarray | None = None  # qpos where the step starts (set_start)
        self.start_clearance = np.inf  # the hands' clearance there [m]
        self._d_start: np.ndarray | None = None  # per part pair, there [m]
        self._mid = mujoco.MjData(model)
        self._jac = {
            side: (np.zeros((len(b), 3, model.nv)), np.zeros((len(b), 3, model.nv)))
            for side, b in self.bodies.items()
        }
        # None: the rows above; "primary": only the capsules of the pose sent; "hold": those,
        # and pairs inside the margin may only not get closer; "off": no rows (ArmIK._step's
        # fallbacks, in this order, where the QP is infeasible)
        self.relax: str | None = None

    def set_hand(
        self,
        side: str,
        seg: np.ndarray,
        radii: np.ndarray,
        part: np.ndarray,
        primary: np.ndarray | None = None,
    ) -> None:
        """Give one hand's capsules: axes ``seg`` (N, 2, 3) in its palm frame [m], radii
        (N,) [m], ``part`` (N,) 0..n_parts-1; ``primary`` (N,) bool marks the capsules of the
        pose that is sent (default: all), the ones kept in the ``"primary"`` fallback."""
        seg = np.ascontiguousarray(seg, dtype=float).reshape(-1, 2, 3)
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        part = np.ascontiguousarray(part, dtype=np.int64).reshape(-1)
        primary = np.ones(len(seg), bool) if primary is None else np.asarray(primary, bool)
        if not (len(seg) == len(radii) == len(part) == len(primary)) or not np.isfinite(seg).all():
            raise ValueError("set_hand needs finite (N, 2, 3) segments with N radii and parts")
        if len(part) and (part.min() < 0 or part.max() >= self.n_parts):
            raise ValueError(f"parts must be 0-{self.n_parts - 1}")
        l_seg, l_rad, l_body = self._links[side]
        l_part = self.n_parts + np.arange(len(l_rad), dtype=np.int64)

        def pack(keep: np.ndarray) -> tuple[np.ndarray, ...]:
            k = int(keep.sum())
            return (
                np.ascontiguousarray(np.concatenate([seg[keep], l_seg])),
                np.concatenate([radii[keep], l_rad]),
                np.concatenate([part[keep], l_part]),
                np.concatenate([np.zeros(k, dtype=np.int64), l_body]),
                np.concatenate([np.zeros(k, dtype=bool), np.ones(len(l_rad), dtype=bool)]),
            )

        self._hands[side] = pack(np.ones(len(seg), bool))
        self._primary[side] = pack(primary)

    def set_start(self, data: mujoco.MjData | None, *, sweep: bool = True) -> None:
        """Where the step starts (the last frame's solution; None: nowhere; ``sweep`` False:
        there, but no path into it, e.g. a sentence's first frame). The rows then
        also hold at the middle of the straight joint-space path from there to the
        configuration solved (a pair can end clear on both frames and pass through each
        other in between when the arms swing the hands past each other): the middle moves
        half as far as the end for a QP step, so its rows carry half the Jacobian. The robot
        follows a smooth curve through the frames, close to but not on that path."""
        if data is not None and self.active:
            self._d_start = self.closest(data)[0].copy()
        else:
            self._d_start = None
        self.start_clearance = float(self._d_start.min()) if self._d_start is not None else np.inf
        if not sweep:  # no path into it: neither the middle rows nor the approach bound
            self._d_start = None
        if data is None or not (self.sweep and sweep):
            self._start = None
            return
        self._start = data.qpos.copy()

    def clear(self) -> None:
        """Forget both hands' phalanges (no rows until they are given again)."""
        self._hands.clear()
        self._primary.clear()

    @property
    def active(self) -> bool:
        """True once both hands are given."""
        return all(s in self._hands for s in SIDES)

    def closest(self, data: mujoco.MjData) -> tuple[np.ndarray, ...]:
        """The closest pair per part pair at ``data``'s kinematics: clearance (P, P) [m]
        (inf: no pair), left point, right point (P, P, 3) [m, world], the unit vector from
        left to right (P, P, 3), and the index of each point's body in :attr:`bodies` of its
        side (P, P); P = n_parts + n_links + 1 (the last: the palm)."""
        hands = self._primary if self.relax in ("primary", "hold") else self._hands
        (sl, rl, pl, bl, ll), (sr, rr, pr, br, lr) = hands["left"], hands["right"]
        b_l, b_r = self.bodies["left"], self.bodies["right"]
        closest_parts(
            sl, rl, pl, bl, ll, sr, rr, pr, br, lr, self._boxes["left"], self._boxes["right"],
            data.xmat[b_l].reshape(-1, 3, 3), data.xpos[b_l],
            data.xmat[b_r].reshape(-1, 3, 3), data.xpos[b_r],
            self._samples, self.detection_distance,
            self._d, self._pl, self._pr, self._n, self._bl, self._br,
        )  # fmt: skip
        return self._d, self._pl, self._pr, self._n, self._bl, self._br

    def _rows(
        self, model: mujoco.MjData, data: mujoco.MjData, scale: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """(G, h) of the closest pairs at ``data``'s kinematics, ``scale`` times the QP step
        moving them (1 at the end of the step, 1/2 at its middle)."""
        d, p_l, p_r, n, b_l, b_r = self.closest(data)
        near = d < self.detection_distance
        if not near.any():
            return None
        d, p_l, p_r, n, b_l, b_r = (a[near] for a in (d, p_l, p_r, n, b_l, b_r))
        demand = self.gain * (d - self.minimum_distance)
        if scale == 1.0 and self._d_start is not None and self.approach_gain < 1.0:
            # the frame may close at most approach_gain of each pair's gap at its start (a pair
            # beyond the detection distance there was at least that far apart)
            start = np.minimum(self._d_start[near], self.detection_distance)
            target = (1.0 - self.approach_gain) * start + self.approach_gain * self.minimum_distance
            demand = np.minimum(demand, d - target)
        for side in SIDES:
            jp, jr = self._jac[side]
            for k, b in enumerate(self.bodies[side]):
                mujoco.mj_jacBody(model, data, jp[k], jr[k], b)
        (jp_l, jr_l), (jp_r, jr_r) = self._jac["left"], self._jac["right"]
        x_l = data.xpos[np.asarray(self.bodies["left"])[b_l]]
        x_r = data.xpos[np.asarray(self.bodies["right"])[b_r]]
        # n . (v_R(p_R) - v_L(p_L)), v(p) = J_o dq + w x (p - x_body)
        rate = (
            np.einsum("pi,piv->pv", n, jp_r[b_r] - jp_l[b_l])
            + np.einsum("pi,piv->pv", cross_rows(p_r - x_r, n), jr_r[b_r])
            - np.einsum("pi,piv->pv", cross_rows(p_l - x_l, n), jr_l[b_l])
        )
        floor = 0.0 if self.relax == "hold" else -self.max_separation
        return -scale * rate, np.maximum(demand, floor)

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float):
        """The rows of the module docstring (bound on the displacement: ``dt`` unused), at
        the configuration and, after :meth:`set_start`, at the middle of the path to it."""
        del dt
        if not self.active or self.relax == "off":
            return mink.Constraint()
        model, data = configuration.model, configuration.data
        end = self._rows(model, data, 1.0)
        rows = [end]
        # the middle: unless the hands are beyond the detection distance at both ends (a
        # frame's motion cannot take them through each other and back out that far)
        if (
            self._start is not None
            and self.relax is None
            and (end is not None or self.start_clearance < self.detection_distance)
        ):
            mid = self._mid
            mid.qpos[:] = 0.5 * (self._start + data.qpos)  # hinge joints only
            mujoco.mj_kinematics(model, mid)
            mujoco.mj_comPos(model, mid)  # mj_jacBody reads cdof
            rows.append(self._rows(model, mid, 0.5))
        rows = [r for r in rows if r is not None]
        if not rows:
            return mink.Constraint()
        return mink.Constraint(
            G=np.concatenate([r[0] for r in rows]), h=np.concatenate([r[1] for r in rows])
        )
