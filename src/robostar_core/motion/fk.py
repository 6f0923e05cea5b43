"""Forward kinematics of 133-D motion to 3-D joints, landmarks, wrist and torso frames.

Two backends share one interface, ``skeleton.forward(data: (T, 133)) -> FKResult``:

* :class:`BuiltinSkeleton` (default, no licensed files): the SMPL-X kinematic tree (55
  joints, parents of ``smplx/joint_names.py``) with the neutral betas = 0 rest joints
  (:mod:`skeleton_rest`), plus 15 landmark points rigidly attached to their joint.
* ``robostar.smplx_skeleton.SmplxSkeleton`` (outside the core: it needs torch): the ``smplx``
  package with the user's SMPL-X model files, with the comparison systems' flags
  (``use_pca=False``, ``flat_hand_mean=False``, zero root, fixed
  betas, no translation); landmarks are the model's mesh vertices.

Both output the SMPL-X body frame (+y up, +x body-left, +z forward) translated so that the
pelvis joint is at the origin. The root and body joints 1-11 (hips, spine, legs) are zero.

How the built-in skeleton differs from SMPL-X:

1. Hand mean. With ``flat_hand_mean=False`` SMPL-X adds MANO's mean hand pose to the hand
   dims, so all-zero hand dims are a relaxed, curled hand. MANO's mean needs licensed files;
   the built-in skeleton adds :data:`hand.BUILTIN_HAND_MEAN` instead, a hand-authored
   relaxed curl (MCP 0.30-0.45, PIP 0.45-0.50, DIP 0.20-0.22 rad, thumb opposed 0.35 rad).
   Zero hand dims therefore give a similar, not identical, hand; how far the two means
   differ was not measured (it needs MANO's files). ``BuiltinSkeleton(hand_mean=False)``
   treats the hand dims as relative to the flat hand instead.
2. No mesh: landmarks are fixed offsets (estimates, see :data:`LANDMARKS`) on the head
   and on each distal finger joint, not skinned vertices; no pose correctives, no shape.
3. Expression coefficients do not move any point; the jaw rotates only the jaw joint.

Landmark estimates (rest pose, SMPL-X frame, absolute [m]): nose tip (0, 0.280, 0.110);
vertex eyes (+-0.031, 0.311, 0.075), i.e. on the eye surface 13 mm in front of the eyeball
centre joints 23/24; ears (+-0.072, 0.300, 0.000) at the lateral extremes of the head;
fingertips at ``joint3 + L * unit(joint3 - joint2)`` with distal phalanx lengths L =
thumb 24, index 22, middle 24, ring 23, pinky 20 mm. These are anthropometric estimates for
an adult neutral head/hand of SMPL-X size, not measured from the SMPL-X mesh.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal, Protocol

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.errors import SkeletonModelError, UnknownJointError
from robostar_core.motion.hand import BUILTIN_HAND_MEAN
from robostar_core.motion.motion import check_motion_array
from robostar_core.motion.rotation import axis_angle_to_matrix
from robostar_core.motion.skeleton_rest import (
    SMPLX_JOINT_NAMES,
    SMPLX_PARENTS,
    SMPLX_REST_JOINTS,
)

Side = Literal["left", "right"]
FINGER_ORDER: Final = ("thumb", "index", "middle", "ring", "pinky")
_TIP_LENGTH: Final = {
    "thumb": 0.024,
    "index": 0.022,
    "middle": 0.024,
    "ring": 0.023,
    "pinky": 0.020,
}
_HEAD: Final = SMPLX_JOINT_NAMES.index("head")
# joints the 133-D format can rotate (body 12-21, jaw, hands); all others are identity
_DRIVEN: Final = np.array(
    [
        *layout.BODY_JOINT_SMPLX_IDS,
        layout.JAW_SMPLX_ID,
        *layout.LEFT_HAND_SMPLX_IDS,
        *layout.RIGHT_HAND_SMPLX_IDS,
    ]
)

# Landmark name -> (parent joint name, absolute rest position [m] in the SMPL-X model frame).
_FACE_LANDMARKS_REST: Final = {
    "nose": ("head", (0.0, 0.280, 0.110)),
    "right_eye": ("head", (-0.031, 0.311, 0.075)),
    "left_eye": ("head", (0.031, 0.311, 0.075)),
    "right_ear": ("head", (-0.072, 0.300, 0.000)),
    "left_ear": ("head", (0.072, 0.300, 0.000)),
}


def _fingertip_rest(side: str, finger: str) -> tuple[float, float, float]:
    j2 = SMPLX_REST_JOINTS[SMPLX_JOINT_NAMES.index(f"{side}_{finger}2")]
    j3 = SMPLX_REST_JOINTS[SMPLX_JOINT_NAMES.index(f"{side}_{finger}3")]
    d = (j3 - j2) / np.linalg.norm(j3 - j2)
    return tuple(float(v) for v in j3 + _TIP_LENGTH[finger] * d)  # type: ignore[return-value]


LANDMARKS: Final[dict[str, tuple[str, tuple[float, float, float]]]] = {
    **_FACE_LANDMARKS_REST,
    **{
        f"{s}_{f}_tip": (f"{s}_{f}3", _fingertip_rest(s, f))
        for s in ("left", "right")
        for f in FINGER_ORDER
    },
}
"""Landmark name -> (joint it is rigidly attached to, absolute rest position [m])."""

SKELETON_JOINT_NAMES: Final[tuple[str, ...]] = (*SMPLX_JOINT_NAMES, *LANDMARKS)
"""All points an :class:`FKResult` holds (55 SMPL-X joints, then 15 landmarks): the names
available e.g. for Procrustes fitting of another skeleton onto this one."""

METRIC_BODY_NAMES: Final = (
    "neck",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_ear",
    "right_ear",
    "left_eye",
    "right_eye",
    "nose",
)
"""The 12 upper-body metric joints (K_B = 12) in :meth:`FKResult.metric_body` order."""


def hand_keypoint_names(side: Side) -> tuple[str, ...]:
    """The 21 hand keypoints: wrist, then thumb, index, middle, ring, pinky (joint 1-3 + tip)."""
    _check_side(side)
    names = [f"{side}_wrist"]
    for f in FINGER_ORDER:
        names += [f"{side}_{f}1", f"{side}_{f}2", f"{side}_{f}3", f"{side}_{f}_tip"]
    return tuple(names)


def _check_side(side: str) -> None:
    if side not in ("left", "right"):
        raise UnknownJointError(f"{side}_wrist", ("left_wrist", "right_wrist"))


@dataclass(eq=False)
class FKResult:
    """Forward-kinematics output for T frames and J points.

    Attributes:
        positions: (T, J, 3) point positions [m], SMPL-X body frame, pelvis at the origin.
        rotations: (T, J, 3, 3) world-from-joint rotations (a landmark has its joint's).
        names: the J point names (:data:`SKELETON_JOINT_NAMES` for both backends).
    """

    positions: np.ndarray
    rotations: np.ndarray
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        self._index = {n: i for i, n in enumerate(self.names)}

    def index(self, name: str) -> int:
        """Index of point ``name`` in ``names``; raises :class:`UnknownJointError`."""
        try:
            return self._index[name]
        except KeyError:
            raise UnknownJointError(name, self.names) from None

    def joint(self, name: str) -> np.ndarray:
        """(T, 3) position of one joint or landmark [m]."""
        return self.positions[:, self.index(name)]

    def _gather(self, names: tuple[str, ...]) -> np.ndarray:
        return self.positions[:, [self.index(n) for n in names]]

    def metric_body(self) -> np.ndarray:
        """(T, 12, 3) the metric body joints in :data:`METRIC_BODY_NAMES` order [m]."""
        return self._gather(METRIC_BODY_NAMES)

    def hand_keypoints(self, side: Side) -> np.ndarray:
        """(T, 21, 3) wrist + (3 joints + tip) x thumb, index, middle, ring, pinky [m]."""
        return self._gather(hand_keypoint_names(side))

    def wrist_rotation(self, side: Side) -> np.ndarray:
        """(T, 3, 3) world-from-wrist rotation of ``side``."""
        _check_side(side)
        return self.rotations[:, self.index(f"{side}_wrist")]

    def torso_frame(self) -> np.ndarray:
        """(T, 4, 4) homogeneous world-from-torso transform (torso = spine3 joint) [m]."""
        i = self.index("spine3")
        T = self.positions.shape[0]
        out = np.zeros((T, 4, 4))
        out[:, :3, :3] = self.rotations[:, i]
        out[:, :3, 3] = self.positions[:, i]
        out[:, 3, 3] = 1.0
        return out


class Skeleton(Protocol):
    """What every FK backend provides."""

    names: tuple[str, ...]

    def forward(self, data: np.ndarray) -> FKResult:
        """(T, 133) motion -> :class:`FKResult`."""
        ...


def full_pose_from_motion(data: np.ndarray, *, add_hand_mean: bool = True) -> np.ndarray:
    """(T, 133) motion -> (T, 55, 3) local axis-angle of all SMPL-X joints [rad].

    Root, joints 1-11 and the eyes are zero. With ``add_hand_mean`` the built-in approximate
    mean hand (:data:`hand.BUILTIN_HAND_MEAN`) is added to the hand dims, as smplx does with
    MANO's mean for ``flat_hand_mean=False``.
    """
    T = data.shape[0]
    pose = np.zeros((T, 55, 3))
    pose[:, list(layout.BODY_JOINT_SMPLX_IDS)] = data[:, layout.BODY_JOINTS].reshape(T, 10, 3)
    pose[:, layout.JAW_SMPLX_ID] = data[:, layout.JAW]
    left = data[:, layout.LEFT_HAND].astype(np.float64)
    right = data[:, layout.RIGHT_HAND].astype(np.float64)
    if add_hand_mean:
        left = left + BUILTIN_HAND_MEAN["left"]
        right = right + BUILTIN_HAND_MEAN["right"]
    pose[:, list(layout.LEFT_HAND_SMPLX_IDS)] = left.reshape(T, 15, 3)
    pose[:, list(layout.RIGHT_HAND_SMPLX_IDS)] = right.reshape(T, 15, 3)
    return pose


def tree_levels(parents: tuple[int, ...]) -> list[np.ndarray]:
    """Joint indices grouped by depth in the tree (level 0 = the root), for batched FK."""
    depth = []
    for p in parents:
        depth.append(0 if p < 0 else depth[p] + 1)
    d = np.array(depth)
    return [np.flatnonzero(d == k) for k in range(d.max() + 1)]


def chain_rotations(local: np.ndarray, parents: tuple[int, ...]) -> np.ndarray:
    """Compose (T, J, 3, 3) local rotations down a tree into world-from-joint rotations.

    ``parents[j] < j`` is required (topological order); ``parents[0] == -1``. Joints of
    one tree depth are composed together (one matmul per level).
    """
    world = np.empty_like(local)
    par = np.asarray(parents)
    for level in tree_levels(parents):
        if par[level[0]] < 0:
            world[:, level] = local[:, level]
        else:
            world[:, level] = world[:, par[level]] @ local[:, level]
    return world


class BuiltinSkeleton:
    """SMPL-X topology and neutral rest joints, no licensed files (see the module docstring).

    Args:
        rest_joints: optional (55, 3) absolute rest positions [m] to use instead of the SMPL-X
            neutral ones (e.g. a scaled skeleton); the landmarks are moved rigidly with their
            joint's rest offset.
        hand_mean: add :data:`hand.BUILTIN_HAND_MEAN` to the hand dims (default True, the
            133-D convention); False treats the hand dims as relative to the flat hand.
    """

    def __init__(self, *, rest_joints: np.ndarray | None = None, hand_mean: bool = True) -> None:
        rest = SMPLX_REST_JOINTS if rest_joints is None else np.asarray(rest_joints, float)
        if rest.shape != (55, 3) or not np.isfinite(rest).all():
            raise SkeletonModelError(f"rest_joints must be finite (55, 3), got {rest.shape}")
        self.names: tuple[str, ...] = SKELETON_JOINT_NAMES
        self.parents: tuple[int, ...] = SMPLX_PARENTS
        self.hand_mean = bool(hand_mean)
        self.rest_joints = rest - rest[0]  # pelvis at the origin
        # offsets of each joint from its parent at rest [m], (55, 3)
        self._offsets = np.array(
            [
                self.rest_joints[j] - (self.rest_joints[p] if p >= 0 else 0)
                for j, p in enumerate(self.parents)
            ]
        )
        lm_parent = []
        lm_offset = []
        for parent_name, pos in LANDMARKS.values():
            pj = SMPLX_JOINT_NAMES.index(parent_name)
            lm_parent.append(pj)
            # keep the estimate's offset from its SMPL-X neutral joint
            lm_offset.append(np.asarray(pos) - SMPLX_REST_JOINTS[pj])
        self._lm_parent = np.array(lm_parent)
        self._levels = tree_levels(self.parents)
        self._lm_offset = np.array(lm_offset)  # (15, 3)

    def rest_positions(self) -> np.ndarray:
        """(J, 3) rest positions of all points (joints + landmarks) [m], pelvis at the origin."""
        return self._forward(np.zeros((1, layout.DIM), np.float32), add_mean=False).positions[0]

    def forward(self, data: np.ndarray) -> FKResult:
        """(T, 133) motion -> :class:`FKResult` with J = 70 points.

        Raises the :mod:`motion.errors` shape/finite errors on bad input.
        """
        return self._forward(check_motion_array(data, what="FK input"), add_mean=self.hand_mean)

    def _forward(self, data: np.ndarray, *, add_mean: bool) -> FKResult:
        T = data.shape[0]
        pose = full_pose_from_motion(data, add_hand_mean=add_mean)  # (T, 55, 3)
        local = np.broadcast_to(np.eye(3), (T, 55, 3, 3)).copy()
        local[:, _DRIVEN] = axis_angle_to_matrix(pose[:, _DRIVEN])  # others stay identity
        world = chain_rotations(local, self.parents)  # (T, 55, 3, 3)
        pos = np.empty((T, 55, 3))
        par = np.asarray(self.parents)
        for level in self._levels:
            if par[level[0]] < 0:
                pos[:, level] = self._offsets[level]
            else:
                p = par[level]
                pos[:, level] = pos[:, p] + np.einsum(
                    "tjab,jb->tja", world[:, p], self._offsets[level]
                )
        lm_rot = world[:, self._lm_parent]  # (T, 15, 3, 3)
        lm_pos = pos[:, self._lm_parent] + np.einsum("tlij,lj->tli", lm_rot, self._lm_offset)
        return FKResult(
            positions=np.concatenate([pos, lm_pos], axis=1),
            rotations=np.concatenate([world, lm_rot], axis=1),
            names=self.names,
        )


__all__ = [
    "FINGER_ORDER",
    "LANDMARKS",
    "METRIC_BODY_NAMES",
    "SKELETON_JOINT_NAMES",
    "BuiltinSkeleton",
    "FKResult",
    "Skeleton",
    "chain_rotations",
    "full_pose_from_motion",
    "hand_keypoint_names",
]
