"""Exporting generated motion and robot trajectories to formats other tools open.

- ``.pose`` (the `pose-format` library; the sign.mt ecosystem opens it): 3-D keypoints from
  forward kinematics: the 12 metric body joints and 21 points per hand, in metres, in the
  SMPL-X body frame (+y up, +x body-left, +z forward), confidence 1.
- SMPL-X parameters: an ``.npz`` with root/body/hand/jaw poses and expression (axis-angle,
  radians; dropped joints are zero) + fps, and SOKE's How2Sign per-frame pickle layout (the
  loader in ``robostar_generator.data.how2sign`` reads it back).
- Robot joint trajectories as CSV: one row per frame, ``time_s`` then one column per joint
  [rad] (and ``<joint>_vel`` [rad/s] if velocities are given).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robostar_generator.motion import Motion, layout
from robostar_generator.motion.fk import (
    METRIC_BODY_NAMES,
    BuiltinSkeleton,
    FKResult,
    hand_keypoint_names,
)

__all__ = ["pose_from_fk", "write_joint_csv", "write_pose", "write_smplx_npz", "write_smplx_pkl"]

METRIC_BODY = METRIC_BODY_NAMES  # the 12 metric body joints, fk's order
BODY_LIMBS = [
    (0, 1),
    (0, 2),
    (1, 3),
    (2, 4),
    (3, 5),
    (4, 6),
    (0, 11),
    (11, 9),
    (11, 10),
    (9, 7),
    (10, 8),
]
# hand points: wrist, then thumb, index, middle, ring, pinky (3 joints + tip each)
HAND_LIMBS = [(0, 1 + 4 * f) for f in range(5)] + [
    (1 + 4 * f + k, 2 + 4 * f + k) for f in range(5) for k in range(3)
]


def pose_from_fk(fk: FKResult, fps: float):
    """FK result -> a pose_format Pose with BODY, LEFT_HAND, RIGHT_HAND components [m]."""
    from pose_format import Pose
    from pose_format.numpy.pose_body import NumPyPoseBody
    from pose_format.pose_header import PoseHeader, PoseHeaderComponent, PoseHeaderDimensions

    parts = [
        ("BODY", list(METRIC_BODY), BODY_LIMBS, fk.metric_body()),
        ("LEFT_HAND", list(hand_keypoint_names("left")), HAND_LIMBS, fk.hand_keypoints("left")),
        ("RIGHT_HAND", list(hand_keypoint_names("right")), HAND_LIMBS, fk.hand_keypoints("right")),
    ]
    components = [
        PoseHeaderComponent(name, points, limbs, [(255, 128, 0)] * len(limbs), "XYZC")
        for name, points, limbs, _ in parts
    ]
    header = PoseHeader(0.1, PoseHeaderDimensions(width=1, height=1, depth=1), components)
    xyz = np.concatenate([p[3] for p in parts], axis=1).astype(np.float32)  # (T, P, 3)
    data = xyz[:, None]  # (T, people=1, P, 3)
    conf = np.ones(data.shape[:3], dtype=np.float32)
    return Pose(header, NumPyPoseBody(fps=float(fps), data=data, confidence=conf))


def write_pose(motion: Motion, path: str | Path, *, skeleton=None) -> Path:
    """Write ``motion`` as a ``.pose`` file of 3-D keypoints (see the module docstring)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fk = (skeleton or BuiltinSkeleton()).forward(motion.data)
    with path.open("wb") as f:
        pose_from_fk(fk, motion.fps).write(f)
    return path


def write_smplx_npz(motion: Motion, path: str | Path) -> Path:
    """SMPL-X parameters (T, .) per key [rad] + fps and text, as a compressed npz."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    params = layout.to_smplx_params(motion.data)
    np.savez_compressed(path, **params, fps=np.float32(motion.fps), text=np.str_(motion.text))
    return path


def write_smplx_pkl(motion: Motion, root: str | Path, *, split: str = "test") -> Path:
    """SOKE's How2Sign layout for one clip (per-frame pickles + CSV); returns the CSV path."""
    from robostar_generator.data.how2sign import write_split

    name = motion.name or "robostar_clip"
    clip = Motion(motion.data, fps=motion.fps, text=motion.text, name=name)
    return write_split(root, split, [clip])


def write_joint_csv(
    names: Sequence[str],
    positions: np.ndarray,
    fps: float,
    path: str | Path,
    *,
    velocities: np.ndarray | None = None,
) -> Path:
    """Robot joint trajectory -> CSV (time_s, joints [rad], optional velocities [rad/s])."""
    q = np.asarray(positions, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(names):
        raise ValueError(f"positions must be (T, {len(names)}), got {q.shape}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = ["time_s", *names]
    cols = [np.arange(len(q)) / float(fps), *q.T]
    if velocities is not None:
        v = np.asarray(velocities, dtype=np.float64)
        if v.shape != q.shape:
            raise ValueError(f"velocities must be {q.shape}, got {v.shape}")
        header += [f"{n}_vel" for n in names]
        cols += list(v.T)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(np.stack(cols, axis=1).round(6).tolist())
    return path
