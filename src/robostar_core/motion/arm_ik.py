"""Analytic two-bone arm IK on the built-in skeleton (shoulder 3-DoF + elbow hinge + wrist).

Places a wrist at a target position [m] (SMPL-X body frame, pelvis at the origin) with the
spine and collars at zero, and orients the hand by a forearm twist and a wrist flexion:

1. Law of cosines on the rest upper-arm / forearm lengths gives the elbow angle; the elbow
   lies on the circle around the shoulder->target axis, at the point closest to a preferred
   "elbow down and out" direction (:data:`DEFAULT_ELBOW_HINT`, the swivel of a signer).
2. The shoulder rotation maps the rest upper-arm direction and the rest elbow hinge axis
   (vertical in the T-pose with palms down) onto the solved upper arm and the hinge
   ``upper x forearm``; the elbow is a rotation about the rest hinge axis.
3. Because the rest arm is slightly bent and not exactly perpendicular to the hinge axis,
   the result is refined by re-targeting with the residual (6 passes: ~1e-5 m).
4. The wrist rotation is ``twist about the rest forearm axis`` then ``flexion about the
   rest palm-flexion axis`` (left: -z; palm-ward positive). Positive twist is supination.
   Twist 0 with this swivel gives the "thumb up, palm facing the midline" neutral forearm.

Everything is solved for a left arm; the right arm is the mirror image (the right rest arm
mirrored into x > 0, solved, and the axis-angles mirrored back), so the same numbers mean
the anatomically same thing on both sides. Vectorised over frames.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from robostar_core.motion.errors import MotionShapeError
from robostar_core.motion.hand import MIRROR
from robostar_core.motion.rotation import axis_angle_to_matrix, matrix_to_axis_angle
from robostar_core.motion.skeleton_rest import SMPLX_JOINT_NAMES, SMPLX_REST_JOINTS

Side = Literal["left", "right"]
_X_MIRROR = np.array([-1.0, 1.0, 1.0])
DEFAULT_ELBOW_HINT = (0.8, -1.0, -0.1)
"""Preferred elbow direction (left arm: out, down, slightly back). With it the elbow stays
beside the torso (upper arm ~20 deg abducted at the median on SynthSign) instead of inside it."""


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _rest_arm(side: Side, rest_joints: np.ndarray) -> tuple[np.ndarray, ...]:
    """Collar, shoulder, elbow, wrist rest positions (pelvis at 0), mirrored to x > 0 if right."""
    pel = rest_joints[0]
    names = ("collar", "shoulder", "elbow", "wrist")
    pts = [rest_joints[SMPLX_JOINT_NAMES.index(f"{side}_{j}")] - pel for j in names]
    if side == "right":
        pts = [p * _X_MIRROR for p in pts]
    return tuple(pts)


def solve_arm(
    target: np.ndarray,
    *,
    side: Side,
    twist: np.ndarray | float = 0.0,
    flexion: np.ndarray | float = 0.0,
    elbow_hint: np.ndarray | tuple[float, float, float] = DEFAULT_ELBOW_HINT,
    collar: np.ndarray | None = None,
    rest_joints: np.ndarray = SMPLX_REST_JOINTS,
    iterations: int = 6,
) -> dict[str, np.ndarray]:
    """Solve shoulder/elbow/wrist axis-angles for wrist targets.

    Args:
        target: (T, 3) wrist targets [m], body frame, pelvis at the origin.
        side: which arm.
        twist: (T,) or scalar forearm twist [rad], supination positive.
        flexion: (T,) or scalar wrist flexion [rad], palm-ward positive.
        elbow_hint: (3,) or (T, 3) preferred elbow direction from the shoulder for a *left*
            arm (x = out); mirrored for the right arm.
        collar: (3,) or (T, 3) axis-angle of this side's collar joint as stored in the 133-D
            format [rad] (default zero); the shoulder moves with it and the returned shoulder
            rotation is local to the collar.
        rest_joints: (55, 3) rest skeleton [m] (default SMPL-X neutral).
        iterations: residual refinement passes.
    Returns:
        ``{"shoulder": (T,3), "elbow": (T,3), "wrist": (T,3)}`` local axis-angles [rad] and
        ``"reached"`` (T,) wrist position error after the solve [m].
    Targets beyond reach are pulled onto the reachable shell (99.5 % of the arm length).
    """
    target = np.asarray(target, dtype=np.float64)
    if target.ndim != 2 or target.shape[1] != 3:
        raise MotionShapeError(f"target must have shape (T, 3), got {target.shape}")
    T = target.shape[0]
    C0, S0, E0, W0 = _rest_arm(side, np.asarray(rest_joints, dtype=np.float64))
    aa_c = (
        np.zeros((T, 3)) if collar is None else np.broadcast_to(np.asarray(collar, float), (T, 3))
    )
    P = axis_angle_to_matrix(aa_c * MIRROR if side == "right" else aa_c)  # world-from-collar
    S = C0 + np.einsum("tij,j->ti", P, S0 - C0)  # (T, 3) shoulder positions
    tgt = target * _X_MIRROR if side == "right" else target.copy()
    a = np.linalg.norm(E0 - S0)
    b = np.linalg.norm(W0 - E0)
    u0 = _unit(E0 - S0)
    f0 = _unit(W0 - E0)
    down = np.array([0.0, -1.0, 0.0])  # hinge axis of the T-pose arm, palms down
    h0 = _unit(down - np.dot(down, u0) * u0)
    B_rest = np.stack([u0, h0, np.cross(u0, h0)], axis=-1)  # columns
    g = _unit(np.broadcast_to(np.asarray(elbow_hint, dtype=np.float64), (T, 3)))

    goal = tgt.copy()
    for _ in range(max(1, iterations)):
        dvec = goal - S
        d = np.linalg.norm(dvec, axis=-1)
        n = _unit(dvec)
        d = np.clip(d, abs(a - b) + 1e-3, 0.995 * (a + b))
        cos_al = np.clip((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0)
        sin_al = np.sqrt(1.0 - cos_al**2)
        gp = g - np.sum(n * g, axis=-1, keepdims=True) * n
        bad = np.linalg.norm(gp, axis=-1) < 1e-6
        if bad.any():  # target straight along the hint: use "backward" instead
            alt = np.array([0.0, 0.0, -1.0])
            gp[bad] = alt - (n[bad] @ alt)[:, None] * n[bad]
        gp = _unit(gp)
        u = cos_al[:, None] * n + sin_al[:, None] * gp
        E = S + a * u
        v = _unit(S + d[:, None] * n - E)
        h = _unit(np.cross(u, v))
        B = np.stack([u, h, np.cross(u, h)], axis=-1)  # (T, 3, 3) columns
        R_s = B @ B_rest.T
        v_loc = np.einsum("tji,tj->ti", R_s, v)  # R_s^T v
        f0p = _unit(f0 - np.dot(f0, h0) * h0)
        sin_t = np.cross(f0p, v_loc) @ h0
        cos_t = v_loc @ f0p
        theta = np.arctan2(sin_t, cos_t)
        R_e = axis_angle_to_matrix(theta[:, None] * h0)
        wrist = S + R_s @ (E0 - S0) + np.einsum("tij,tjk,k->ti", R_s, R_e, W0 - E0)
        err = tgt - wrist
        goal = goal + err
    twist = np.broadcast_to(np.asarray(twist, dtype=np.float64), (T,))
    flexion = np.broadcast_to(np.asarray(flexion, dtype=np.float64), (T,))
    R_tw = axis_angle_to_matrix(-twist[:, None] * f0)  # left supination: about -forearm
    R_fl = axis_angle_to_matrix(flexion[:, None] * np.array([0.0, 0.0, -1.0]))
    out = {
        "shoulder": matrix_to_axis_angle(np.swapaxes(P, -1, -2) @ R_s),
        "elbow": theta[:, None] * h0,
        "wrist": matrix_to_axis_angle(R_tw @ R_fl),
    }
    if side == "right":
        out = {k: v * MIRROR for k, v in out.items()}
    out["reached"] = np.linalg.norm(err, axis=-1)
    return out
