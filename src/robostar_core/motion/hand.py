"""Anatomical parameterisation of the 45-D SMPL-X hand pose (15 joints x axis-angle).

The SMPL-X rest hand is flat, palm facing -y, fingers along +x (left) / -x (right). For each
hand joint this module derives two axes from the rest skeleton (:mod:`skeleton_rest`):

* flexion axis ``cross(bone direction, palm normal)`` with palm normal ``-y``: a positive
  angle curls the finger toward the palm;
* abduction axis along the palm normal, signed so that a positive angle fans the finger away
  from the middle finger (index toward the thumb, ring/pinky toward the ulnar side).

The thumb additionally has an opposition axis at ``thumb1``: the hand's long axis, signed so
that a positive angle swings the thumb under the palm toward the fingers.

All poses here are *relative to the flat hand*. The 133-D format stores hands relative to the
MANO mean hand (``flat_hand_mean=False``); :data:`BUILTIN_HAND_MEAN` is this project's
documented approximation of that mean (see :mod:`fk`), and :func:`to_mean_relative` /
:func:`to_flat_relative` convert. Left/right poses are mirror images: a left axis-angle
``(x, y, z)`` corresponds to the right ``(x, -y, -z)`` (reflection in the x = 0 plane).
"""

from __future__ import annotations

from typing import Final, Literal

import numpy as np

from robostar_core.motion.errors import MotionShapeError
from robostar_core.motion.layout import HAND_JOINT_NAMES
from robostar_core.motion.skeleton_rest import (
    SMPLX_JOINT_NAMES,
    SMPLX_PARENTS,
    SMPLX_REST_JOINTS,
)

Side = Literal["left", "right"]
FINGERS: Final = ("thumb", "index", "middle", "ring", "pinky")
# finger -> indices (0..14) of its three joints in the 15-joint hand block
FINGER_JOINTS: Final[dict[str, tuple[int, int, int]]] = {
    f: tuple(HAND_JOINT_NAMES.index(f"{f}{k}") for k in (1, 2, 3))  # type: ignore[misc]
    for f in FINGERS
}
MIRROR: Final = np.array([1.0, -1.0, -1.0])  # left axis-angle <-> right axis-angle
_PALM_NORMAL: Final = np.array([0.0, -1.0, 0.0])  # palm faces down in the rest pose


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _left_hand_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flexion (15,3), abduction (15,3) axes and the thumb opposition axis (3,), left hand."""
    names = SMPLX_JOINT_NAMES
    flex = np.zeros((15, 3))
    abd = np.zeros((15, 3))
    for k, jn in enumerate(HAND_JOINT_NAMES):
        j = names.index(f"left_{jn}")
        finger, level = jn[:-1], int(jn[-1])
        if level < 3:
            child = names.index(f"left_{finger}{level + 1}")
            bone = SMPLX_REST_JOINTS[child] - SMPLX_REST_JOINTS[j]
        else:
            bone = SMPLX_REST_JOINTS[j] - SMPLX_REST_JOINTS[SMPLX_PARENTS[j]]
        flex[k] = _unit(np.cross(_unit(bone), _PALM_NORMAL))
        # +y rotation moves a +x finger toward -z (ulnar side for the left hand)
        sign = {"index": -1.0, "middle": 0.0, "ring": 0.5, "pinky": 1.0, "thumb": -1.0}[finger]
        abd[k] = sign * np.array([0.0, 1.0, 0.0])
    opposition = np.array([1.0, 0.0, 0.0])  # rotates the (+z) thumb toward -y (under the palm)
    return flex, abd, opposition


FLEX_AXES_LEFT, ABDUCTION_AXES_LEFT, THUMB_OPPOSITION_AXIS_LEFT = _left_hand_axes()


def mirror_hand(pose: np.ndarray) -> np.ndarray:
    """Mirror (..., 45) hand poses between left and right (an involution)."""
    pose = np.asarray(pose)
    if pose.shape[-1] != 45:
        raise MotionShapeError(f"hand pose must have last dimension 45, got {pose.shape}")
    return (pose.reshape(*pose.shape[:-1], 15, 3) * MIRROR).reshape(pose.shape)


def hand_pose(
    flexion: np.ndarray,
    *,
    abduction: np.ndarray | None = None,
    thumb_opposition: np.ndarray | float = 0.0,
    side: Side = "left",
) -> np.ndarray:
    """Build flat-relative 45-D hand poses from anatomical angles.

    Args:
        flexion: (..., 15) flexion angle per hand joint (``HAND_JOINT_NAMES`` order) [rad];
            positive curls toward the palm.
        abduction: (..., 5) spread per finger in ``FINGERS`` order (thumb, index, middle,
            ring, pinky) [rad], applied at joint 1 of each finger; positive fans out.
        thumb_opposition: (...) rotation of ``thumb1`` about the hand's long axis [rad].
        side: "left" or "right".
    Returns:
        (..., 45) axis-angle, relative to the flat SMPL-X rest hand.

    The per-joint rotation is the sum of the axis-angle vectors (flexion + abduction +
    opposition); for the moderate angles of hand poses this is close to their composition.
    """
    flexion = np.asarray(flexion, dtype=np.float64)
    if flexion.shape[-1] != 15:
        raise MotionShapeError(f"flexion must have last dimension 15, got {flexion.shape}")
    lead = flexion.shape[:-1]
    aa = flexion[..., None] * FLEX_AXES_LEFT  # (..., 15, 3)
    if abduction is not None:
        abduction = np.asarray(abduction, dtype=np.float64)
        if abduction.shape[-1] != 5:
            raise MotionShapeError(f"abduction must have last dimension 5, got {abduction.shape}")
        for fi, finger in enumerate(FINGERS):
            j1 = FINGER_JOINTS[finger][0]
            aa[..., j1, :] += abduction[..., fi, None] * ABDUCTION_AXES_LEFT[j1]
    opp = np.broadcast_to(np.asarray(thumb_opposition, dtype=np.float64), lead)
    aa[..., FINGER_JOINTS["thumb"][0], :] += opp[..., None] * THUMB_OPPOSITION_AXIS_LEFT
    pose = aa.reshape(*lead, 45)
    return mirror_hand(pose) if side == "right" else pose


def _builtin_hand_mean_left() -> np.ndarray:
    # A relaxed, slightly curled hand (hand-authored; not MANO's licensed mean): MCP/PIP/DIP
    # flexion growing from index to pinky, thumb slightly opposed and flexed.
    flex = np.zeros(15)
    for finger, (mcp, pip, dip) in {
        "index": (0.30, 0.45, 0.20),
        "middle": (0.35, 0.50, 0.22),
        "ring": (0.40, 0.50, 0.22),
        "pinky": (0.45, 0.45, 0.20),
        "thumb": (0.10, 0.15, 0.20),
    }.items():
        for ang, j in zip((mcp, pip, dip), FINGER_JOINTS[finger], strict=True):
            flex[j] = ang
    return hand_pose(flex, abduction=np.array([0.0, 0.05, 0.0, 0.05, 0.10]), thumb_opposition=0.35)


BUILTIN_HAND_MEAN: Final[dict[str, np.ndarray]] = {
    "left": _builtin_hand_mean_left(),
    "right": mirror_hand(_builtin_hand_mean_left()),
}
"""Approximate relaxed mean hand (45-D, flat-relative, per side) used by the built-in skeleton
in place of MANO's ``hands_mean`` (which needs licensed files)."""


def to_mean_relative(flat_pose: np.ndarray, side: Side) -> np.ndarray:
    """(..., 45) flat-relative hand pose -> the 133-D convention (minus the built-in mean)."""
    return np.asarray(flat_pose) - BUILTIN_HAND_MEAN[side]


def to_flat_relative(pose: np.ndarray, side: Side) -> np.ndarray:
    """(..., 45) hand pose in the 133-D convention -> flat-relative (plus the built-in mean)."""
    return np.asarray(pose) + BUILTIN_HAND_MEAN[side]
