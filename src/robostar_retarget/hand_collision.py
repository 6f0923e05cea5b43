"""Self-collision of one hand: capsule phalanges against each other and against the palm box.

The hand retargeter (:mod:`robostar_retarget.hand`) adds one hinge residual per checked pair,
``weight * max(0, margin - clearance)``, so a solution keeps every phalanx at least
``margin`` [m] away from the other fingers and from the palm. Without it, human finger
geometry scaled onto the robot makes neighbouring fingers overlap (ring over little finger
in a fist, the thumb through the fingers it folds over) by up to 16 mm: a simulator then
fights the contacts (velocity spikes) and real fingers would jam.

Geometry, all in the **palm frame** [m], the frame of :class:`~robostar_retarget.hand.HandModel`:

- finger ``f`` (0 thumb ... 4 little) has four segments, ``i = 0..3``, from the origin of
  link ``i + 1`` to the origin of link ``i + 2`` (the last one to the fingertip site), each a
  capsule of radius ``radii[f, i]`` on body link ``i + 1`` (moved by joints ``0..i``): the
  radius of that body's collision capsule (the largest one of the hand where it has none);
- the palm is the palm body's collision box (centre, rotation, half sizes);
- the clearance of two segments is their distance minus both radii (exact for capsules);
  the clearance of a segment and the palm is checked at ``PALM_SAMPLES`` points along it
  (sphere-box distance minus the radius).

Pairs MuJoCo would never collide (parent-child bodies, ``<contact><exclude>`` pairs) are
skipped, and of the rest only pairs that come within ``prune_distance`` of each other
somewhere in a seeded sample of the joint ranges are kept (most finger pairs never meet).
The gradient of a distance is the contact normal times the difference of the two closest
points' Jacobians (envelope theorem: the closest-point parameters are stationary).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import mujoco
import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from robostar_retarget.hand import HandModel

N_SEGMENTS: Final = 4
PALM_SAMPLES: Final = (0.0, 0.5, 1.0)
DEFAULT_RADIUS: Final = 0.0085  # [m] the embedded Wuji-style model's thumb capsules


@dataclass(frozen=True)
class HandCollisionModel:
    """The checked pairs of one hand (see the module docstring).

    Attributes:
        radii: (5, 4) phalanx capsule radius per finger and segment [m].
        pairs: (P, 4) int ``[f, i, g, j]``: segment ``i`` of finger ``f`` against segment ``j``
            of finger ``g``.
        palm_points: (Q, 2) int ``[f, i]`` and ``palm_s`` (Q,) the position along segment ``i``
            (0 start, 1 end) of each point checked against the palm.
        palm_center: (3,), palm_rotation: (3, 3) (box axes as columns), palm_half: (3,) [m];
            all zero (and no palm points) when the palm has no collision box.
    """

    radii: np.ndarray
    pairs: np.ndarray
    palm_points: np.ndarray
    palm_s: np.ndarray
    palm_center: np.ndarray
    palm_rotation: np.ndarray
    palm_half: np.ndarray

    @property
    def n_rows(self) -> int:
        """Residual rows this model adds to the hand objective."""
        return len(self.pairs) + len(self.palm_points)

    @classmethod
    def from_model(
        cls,
        model: mujoco.MjModel,
        hand: HandModel,
        *,
        prune_distance: float = 0.01,
        samples: int = 4000,
        seed: int = 0,
    ) -> HandCollisionModel:
        """Read radius, palm box and checkable pairs of ``hand`` from ``model``.

        Args:
            prune_distance: keep a pair only if its clearance drops below this [m] in one of
                ``samples`` uniformly drawn joint configurations (seeded by ``seed``).
        """
        bodies = [
            [
                mujoco.mj_name2id(
                    model, mujoco.mjtObj.mjOBJ_BODY, f"{hand.side}_finger{f + 1}_link{i + 1}"
                )
                for i in range(N_SEGMENTS)
            ]
            for f in range(5)
        ]
        radii = np.zeros((5, N_SEGMENTS))
        for g in range(model.ngeom):
            if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE or not (
                model.geom_contype[g] or model.geom_conaffinity[g]
            ):
                continue
            for f in range(5):
                for i in range(N_SEGMENTS):
                    if model.geom_bodyid[g] == bodies[f][i]:
                        radii[f, i] = max(radii[f, i], float(model.geom_size[g, 0]))
        radii[radii == 0] = radii.max() if radii.any() else DEFAULT_RADIUS
        excluded = {int(s) for s in model.exclude_signature}

        def collides(b1: int, b2: int) -> bool:
            if model.body_parentid[b1] == b2 or model.body_parentid[b2] == b1:
                return False
            lo, hi = min(b1, b2), max(b1, b2)
            return ((lo << 16) + hi) not in excluded

        candidates = [
            (f, i, g, j)
            for f in range(5)
            for g in range(f + 1, 5)
            for i in range(N_SEGMENTS)
            for j in range(N_SEGMENTS)
            if collides(bodies[f][i], bodies[g][j])
        ]
        palm = hand.palm_body
        box = [
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == palm
            and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            and (model.geom_contype[g] or model.geom_conaffinity[g])
        ]
        center, rot, half = np.zeros(3), np.zeros((3, 3)), np.zeros(3)
        palm_candidates: list[tuple[int, int]] = []
        if box:
            g = box[0]
            center = model.geom_pos[g].copy()
            mat = np.empty(9)
            mujoco.mju_quat2Mat(mat, model.geom_quat[g])
            rot = mat.reshape(3, 3)
            half = model.geom_size[g].copy()
            palm_candidates = [
                (f, i) for f in range(5) for i in range(N_SEGMENTS) if collides(bodies[f][i], palm)
            ]
        rng = np.random.default_rng(seed)
        q = rng.uniform(hand.lower, hand.upper, size=(samples, hand.lower.size))
        seg = segments(hand.forward(q))  # (S, 5, 4, 2, 3)
        length = np.linalg.norm(seg[0, :, :, 1] - seg[0, :, :, 0], axis=-1)  # (5, 4)
        real = length > 1e-6  # a zero-length segment (two joints at one point) is skipped
        candidates = [(f, i, g, j) for f, i, g, j in candidates if real[f, i] and real[g, j]]
        palm_candidates = [(f, i) for f, i in palm_candidates if real[f, i]]
        full = cls(
            radii=radii,
            pairs=np.array(candidates, dtype=np.int64).reshape(-1, 4),
            palm_points=np.array(
                [(f, i) for f, i in palm_candidates for _ in PALM_SAMPLES], dtype=np.int64
            ).reshape(-1, 2),
            palm_s=np.array([s for _ in palm_candidates for s in PALM_SAMPLES], dtype=float),
            palm_center=center,
            palm_rotation=rot,
            palm_half=half,
        )
        pair_c, palm_c = full.clearances(seg)
        keep_pairs = (pair_c < prune_distance).any(axis=0)
        keep_palm = (palm_c < prune_distance).any(axis=0)
        return cls(
            radii=radii,
            pairs=full.pairs[keep_pairs],
            palm_points=full.palm_points[keep_palm],
            palm_s=full.palm_s[keep_palm],
            palm_center=center,
            palm_rotation=rot,
            palm_half=half,
        )

    def clearances(self, seg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clearances [m] of every pair, (B, P), and palm point, (B, Q), for (B, 5, 4, 2, 3)
        segment end points (:func:`segments`); negative means interpenetration."""
        return self.evaluate(seg)[:2]

    def evaluate(
        self, seg: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        """Clearances plus, for the gradients, closest points and unit normals.

        Returns ``(pair_clearance (B, P), palm_clearance (B, Q), (pa, pb, n_pair),
        (pp, n_palm))``: ``pa``/``pb`` (B, P, 3) closest points on the first/second segment,
        ``n_pair`` (B, P, 3) unit vector from ``pb`` to ``pa``; ``pp`` (B, Q, 3) the palm
        points, ``n_palm`` (B, Q, 3) the unit outward normal of the box at them.
        """
        f, i, g, j = self.pairs.T
        a0, a1 = seg[:, f, i, 0], seg[:, f, i, 1]
        b0, b1 = seg[:, g, j, 0], seg[:, g, j, 1]
        s, t = closest_parameters(a0, a1, b0, b1)
        pa = a0 + s[..., None] * (a1 - a0)
        pb = b0 + t[..., None] * (b1 - b0)
        diff = pa - pb
        dist = np.linalg.norm(diff, axis=-1)
        n_pair = diff / np.maximum(dist, 1e-12)[..., None]
        pair_c = dist - self.radii[f, i] - self.radii[g, j]
        fp, ip = self.palm_points.T
        sp = self.palm_s[None, :, None]
        pp = (1.0 - sp) * seg[:, fp, ip, 0] + sp * seg[:, fp, ip, 1]  # (B, Q, 3)
        d_box, n_local = box_distance((pp - self.palm_center) @ self.palm_rotation, self.palm_half)
        n_palm = n_local @ self.palm_rotation.T
        return pair_c, d_box - self.radii[fp, ip], (pa, pb, n_pair), (pp, n_palm)


def segments(fk: dict[str, np.ndarray]) -> np.ndarray:
    """(B, 5, 4, 2, 3) phalanx segment end points [m] from :meth:`HandModel.forward` output."""
    o = fk["origins"]  # (B, 5, 4, 3)
    tip = fk["points"][:, :, 3]  # (B, 5, 3)
    ends = np.concatenate([o[:, :, 1:], tip[:, :, None]], axis=2)  # (B, 5, 4, 3)
    return np.stack([o, ends], axis=3)


def closest_parameters(
    a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Parameters ``s, t`` in [0, 1] of the closest points of segments a0-a1 and b0-b1.

    Ericson, *Real-Time Collision Detection* (2005), section 5.1.9, vectorised over the leading
    dimensions; segments must have positive length.
    """
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.maximum(np.sum(d1 * d1, -1), 1e-18)
    e = np.maximum(np.sum(d2 * d2, -1), 1e-18)
    f = np.sum(d2 * r, -1)
    c = np.sum(d1 * r, -1)
    b = np.sum(d1 * d2, -1)
    denom = a * e - b * b
    s = np.where(denom > 1e-14, np.clip((b * f - c * e) / np.maximum(denom, 1e-30), 0, 1), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    return s, t


def box_distance(p: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance of points ``p`` (..., 3), in the box frame, to a box of half sizes
    ``half`` centred at the origin, and the unit outward normal (..., 3) at the nearest
    surface point (negative inside: minus the distance to the nearest face)."""
    clamped = np.clip(p, -half, half)
    diff = p - clamped
    out = np.linalg.norm(diff, axis=-1)
    depth = half - np.abs(p)  # (..., 3) >= 0 inside
    k = np.argmin(depth, axis=-1)
    inside_n = np.zeros_like(p)
    np.put_along_axis(
        inside_n,
        k[..., None],
        np.where(np.take_along_axis(p, k[..., None], -1) >= 0, 1.0, -1.0),
        -1,
    )
    inside = out <= 1e-12
    n = np.where(inside[..., None], inside_n, diff / np.maximum(out, 1e-12)[..., None])
    d = np.where(inside, -np.take_along_axis(depth, k[..., None], -1)[..., 0], out)
    return d, n
