"""The one motion format of RoBoSTAR: the 133-D SMPL-X representation.

Every stage (data, tokenizer, generator, evaluation, retargeting, export) reads and writes
motion as float arrays of shape (T, 133) at a stated frame rate, laid out as SOKE's How2Sign
SMPL-X release (axis-angle, radians; expression coefficients unitless):

| dims    | content                                                                  |
|---------|--------------------------------------------------------------------------|
| 0:30    | SMPL-X body joints 12-21: neck, L collar, R collar, head, L shoulder,    |
|         | R shoulder, L elbow, R elbow, L wrist, R wrist (3 axis-angle each)       |
| 30:75   | left hand, 15 joints: index1-3, middle1-3, pinky1-3, ring1-3, thumb1-3   |
| 75:120  | right hand, same order                                                   |
| 120:123 | jaw                                                                      |
| 123:133 | expression (10)                                                          |

A raw SMPL-X frame (179-D: root 3, body 63, lhand 45, rhand 45, jaw 3, shape 10, expr 10)
maps onto it by dropping the root, body joints 1-11 and the shape (``from_smplx_params``).

Part streams (paper sec. 3.1): ``body`` = dims 0:30 + 120:133 (43-D, face included),
``left_hand`` = 30:75 (45-D), ``right_hand`` = 75:120 (45-D).

Hand poses follow smplx's ``flat_hand_mean=False`` convention: they are *relative to the
MANO mean hand pose*, so all-zero hand dims are the relaxed mean hand, not a flat hand.
"""

from __future__ import annotations

from typing import Final

import numpy as np

DIM: Final = 133
DEFAULT_FPS: Final = 24.0  # How2Sign after SOKE's subsampling [frames/s]

# --- raw dimension slices -------------------------------------------------------------
BODY_JOINTS: Final = slice(0, 30)
LEFT_HAND: Final = slice(30, 75)
RIGHT_HAND: Final = slice(75, 120)
JAW: Final = slice(120, 123)
EXPRESSION: Final = slice(123, 133)
FACE: Final = slice(120, 133)  # jaw + expression
MANUAL: Final = slice(0, 120)  # body joints and both hands: what signs with the hands

# SMPL-X joint indices (0-54 skeleton) of the 10 body joints stored in dims 0:30.
BODY_JOINT_SMPLX_IDS: Final = (12, 13, 14, 15, 16, 17, 18, 19, 20, 21)
BODY_JOINT_NAMES: Final = (
    "neck",
    "left_collar",
    "right_collar",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
)
# Hand joint order within a 45-D hand block (SMPL-X / MANO order).
HAND_JOINT_NAMES: Final = (
    "index1", "index2", "index3",
    "middle1", "middle2", "middle3",
    "pinky1", "pinky2", "pinky3",
    "ring1", "ring2", "ring3",
    "thumb1", "thumb2", "thumb3",
)  # fmt: skip
LEFT_HAND_SMPLX_IDS: Final = tuple(range(25, 40))
RIGHT_HAND_SMPLX_IDS: Final = tuple(range(40, 55))
JAW_SMPLX_ID: Final = 22

# --- part streams ----------------------------------------------------------------------
PARTS: Final = ("body", "left_hand", "right_hand")
PART_INDICES: Final[dict[str, np.ndarray]] = {
    "body": np.r_[0:30, 120:133],
    "left_hand": np.arange(30, 75),
    "right_hand": np.arange(75, 120),
}
PART_DIMS: Final = {p: len(ix) for p, ix in PART_INDICES.items()}  # 43, 45, 45

# --- the token format (paper appendix A.3): FSQ levels per part and the codebook sizes ------
BODY_FSQ_LEVELS: Final = (4, 4, 6)  # K = 96
HAND_FSQ_LEVELS: Final = (4, 6, 8)  # K = 192
FSQ_LEVELS: Final = {
    "body": BODY_FSQ_LEVELS,
    "left_hand": HAND_FSQ_LEVELS,
    "right_hand": HAND_FSQ_LEVELS,
}


def codebook_sizes() -> dict[str, int]:
    """Codes per part of the paper's FSQ levels, ``{"body": 96, "left_hand": 192, ...}``
    (a new dict each call: the configs that default to it may change theirs)."""
    return {p: int(np.prod(levels)) for p, levels in FSQ_LEVELS.items()}


def split_parts(x: np.ndarray) -> dict[str, np.ndarray]:
    """Split (..., 133) motion into the three part streams {part: (..., d_p)}."""
    _check_dim(x)
    return {p: x[..., ix] for p, ix in PART_INDICES.items()}


def join_parts(parts: dict[str, np.ndarray]) -> np.ndarray:
    """Inverse of :func:`split_parts`: {part: (..., d_p)} -> (..., 133)."""
    missing = [p for p in PARTS if p not in parts]
    if missing:
        raise KeyError(f"missing part streams {missing}; expected {list(PARTS)}")
    lead = parts["body"].shape[:-1]
    out = np.zeros((*lead, DIM), dtype=np.result_type(*[parts[p] for p in PARTS]))
    for p in PARTS:
        if parts[p].shape[-1] != PART_DIMS[p]:
            raise ValueError(f"part {p!r} has dim {parts[p].shape[-1]}, expected {PART_DIMS[p]}")
        out[..., PART_INDICES[p]] = parts[p]
    return out


def from_smplx_params(
    *,
    body_pose: np.ndarray,
    lhand_pose: np.ndarray,
    rhand_pose: np.ndarray,
    jaw_pose: np.ndarray,
    expression: np.ndarray,
) -> np.ndarray:
    """Build (T, 133) frames from raw SMPL-X parameters.

    Args:
        body_pose: (T, 63) axis-angle of SMPL-X body joints 1-21 [rad]
        lhand_pose, rhand_pose: (T, 45) axis-angle [rad], relative to the MANO mean
        jaw_pose: (T, 3) [rad]
        expression: (T, 10) expression coefficients (only the first 10 are used)
    """
    body_pose = np.asarray(body_pose, dtype=np.float32).reshape(-1, 63)
    T = body_pose.shape[0]
    out = np.zeros((T, DIM), dtype=np.float32)
    out[:, BODY_JOINTS] = body_pose[:, 11 * 3 : 21 * 3]  # joints 12..21
    out[:, LEFT_HAND] = np.asarray(lhand_pose, dtype=np.float32).reshape(T, 45)
    out[:, RIGHT_HAND] = np.asarray(rhand_pose, dtype=np.float32).reshape(T, 45)
    out[:, JAW] = np.asarray(jaw_pose, dtype=np.float32).reshape(T, 3)
    out[:, EXPRESSION] = np.asarray(expression, dtype=np.float32).reshape(T, -1)[:, :10]
    return out


def to_smplx_params(x: np.ndarray) -> dict[str, np.ndarray]:
    """Inverse of :func:`from_smplx_params`; dropped joints (root, 1-11) are zero.

    Returns a dict with ``root_pose`` (T,3), ``body_pose`` (T,63), ``lhand_pose`` (T,45),
    ``rhand_pose`` (T,45), ``jaw_pose`` (T,3), ``expression`` (T,10) [rad / unitless].
    """
    _check_dim(x)
    x = np.asarray(x, dtype=np.float32).reshape(-1, DIM)
    T = x.shape[0]
    body = np.zeros((T, 63), dtype=np.float32)
    body[:, 33:63] = x[:, BODY_JOINTS]
    return {
        "root_pose": np.zeros((T, 3), dtype=np.float32),
        "body_pose": body,
        "lhand_pose": x[:, LEFT_HAND].copy(),
        "rhand_pose": x[:, RIGHT_HAND].copy(),
        "jaw_pose": x[:, JAW].copy(),
        "expression": x[:, EXPRESSION].copy(),
    }


def _check_dim(x: np.ndarray) -> None:
    if x.shape[-1] != DIM:
        raise ValueError(f"motion must have last dimension {DIM}, got shape {tuple(x.shape)}")
