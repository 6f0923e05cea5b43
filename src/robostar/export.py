"""Exporting generated motion and robot trajectories to formats other tools open.

- ``.pose`` (the `pose-format` library; sign.mt's tools open it), by default in the **MediaPipe
  Holistic** layout sign.mt's own files use (:func:`holistic_pose`): components
  ``POSE_LANDMARKS`` (33), ``FACE_LANDMARKS`` (478), ``LEFT_HAND_LANDMARKS`` /
  ``RIGHT_HAND_LANDMARKS`` (21 each, MediaPipe's point order) and ``POSE_WORLD_LANDMARKS`` (33,
  metres), point names as MediaPipe's. Landmarks are placed from forward kinematics where the
  skeleton has the point (joints, and the nose / eye / ear landmarks); every other point (eye
  corners, mouth corners, heels, toes, all face-mesh points but the nose tip) has confidence 0
  and zero coordinates: never made up. The compact 3-D layout of earlier versions
  (``BODY`` 12 points + two hands, metres, :func:`pose_from_fk`) stays available
  (``layout="compact"``).
- SMPL-X animation ``.npz``: by default in the AMASS convention (:func:`write_smplx_npz`:
  ``poses`` (T, 165) = root 3, body 63, jaw 3, eyes 6, hands 90; ``trans``, ``betas``,
  ``gender``, ``mocap_frame_rate`` and ``mocap_framerate``, ``surface_model_type``), or with the
  keyword names of ``smplx``'s forward (``style="smplx"``: ``global_orient``, ``body_pose``,
  ``left_hand_pose``, ``right_hand_pose``, ``jaw_pose``, ``leye_pose``, ``reye_pose``,
  ``expression``, ``betas``, ``transl``); :func:`read_smplx_npz` reads either back to the 133-D
  layout exactly. Hand poses are relative to MANO's mean hand (``smplx`` with
  ``flat_hand_mean=False``, as SOKE's How2Sign release; the file says so in
  ``flat_hand_mean``). SOKE's How2Sign per-frame pickle layout is written too
  (:func:`write_smplx_pkl`).
- Robot joint trajectories as CSV: one row per frame, ``time_s`` then one column per joint
  [rad] (and ``<joint>_vel`` [rad/s] if velocities are given).

Holistic coordinates. World landmarks: metres, origin at the midpoint of the hips, MediaPipe's
axes (x towards the image right = the signer's left, y down, z away from the camera). Image
landmarks (pose, face, hands): an orthographic camera in front of the signer on a
:data:`CANVAS` = 500 x 500 canvas (as sign.mt's files), ``SCALE`` = 500 px per metre, the pixel
column ``250 + 500 x``, the row ``500 (0.75 - y)`` (the pelvis at row 375, the head near the
top), the depth ``250 - 500 z`` in pixels (x, y, z of the SMPL-X body frame, pelvis at the
origin: +y up, +x body-left, +z forward).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robostar_core.motion import Motion, layout
from robostar_core.motion.fk import (
    METRIC_BODY_NAMES,
    BuiltinSkeleton,
    FKResult,
    hand_keypoint_names,
)

__all__ = [
    "CANVAS",
    "HAND_POINTS",
    "POSE_POINTS",
    "holistic_pose",
    "pose_from_fk",
    "read_smplx_npz",
    "write_joint_csv",
    "write_pose",
    "write_smplx_npz",
    "write_smplx_pkl",
]

CANVAS = 500  # [px] width and height of the holistic image landmarks' canvas
SCALE = 500.0  # [px / m] of the orthographic camera
TOP = 0.75  # [m] body-frame height at the canvas' top row

# MediaPipe Pose's 33 landmarks, in its order, and its connections (POSE_CONNECTIONS).
POSE_POINTS: tuple[str, ...] = (
    "NOSE", "LEFT_EYE_INNER", "LEFT_EYE", "LEFT_EYE_OUTER", "RIGHT_EYE_INNER", "RIGHT_EYE",
    "RIGHT_EYE_OUTER", "LEFT_EAR", "RIGHT_EAR", "MOUTH_LEFT", "MOUTH_RIGHT", "LEFT_SHOULDER",
    "RIGHT_SHOULDER", "LEFT_ELBOW", "RIGHT_ELBOW", "LEFT_WRIST", "RIGHT_WRIST", "LEFT_PINKY",
    "RIGHT_PINKY", "LEFT_INDEX", "RIGHT_INDEX", "LEFT_THUMB", "RIGHT_THUMB", "LEFT_HIP",
    "RIGHT_HIP", "LEFT_KNEE", "RIGHT_KNEE", "LEFT_ANKLE", "RIGHT_ANKLE", "LEFT_HEEL", "RIGHT_HEEL",
    "LEFT_FOOT_INDEX", "RIGHT_FOOT_INDEX",
)  # fmt: skip
POSE_LIMBS: tuple[tuple[int, int], ...] = (
    (0, 1), (1, 2), (2, 3), (3, 7), (0, 4), (4, 5), (5, 6), (6, 8), (9, 10), (11, 12), (11, 13),
    (13, 15), (15, 17), (15, 19), (15, 21), (17, 19), (12, 14), (14, 16), (16, 18), (16, 20),
    (16, 22), (18, 20), (11, 23), (12, 24), (23, 24), (23, 25), (24, 26), (25, 27), (26, 28),
    (27, 29), (28, 30), (29, 31), (30, 32), (27, 31), (28, 32),
)  # fmt: skip
# MediaPipe Hands' 21 landmarks and connections (HAND_CONNECTIONS); the same order as
# ``fk.hand_keypoints``: wrist, then thumb, index, middle, ring, pinky (3 joints + tip).
HAND_POINTS: tuple[str, ...] = (
    "WRIST", "THUMB_CMC", "THUMB_MCP", "THUMB_IP", "THUMB_TIP", "INDEX_FINGER_MCP",
    "INDEX_FINGER_PIP", "INDEX_FINGER_DIP", "INDEX_FINGER_TIP", "MIDDLE_FINGER_MCP",
    "MIDDLE_FINGER_PIP", "MIDDLE_FINGER_DIP", "MIDDLE_FINGER_TIP", "RING_FINGER_MCP",
    "RING_FINGER_PIP", "RING_FINGER_DIP", "RING_FINGER_TIP", "PINKY_MCP", "PINKY_PIP",
    "PINKY_DIP", "PINKY_TIP",
)  # fmt: skip
HAND_LIMBS_MP: tuple[tuple[int, int], ...] = (
    (0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (5, 9), (9, 10), (10, 11),
    (11, 12), (9, 13), (13, 14), (14, 15), (15, 16), (13, 17), (0, 17), (17, 18), (18, 19),
    (19, 20),
)  # fmt: skip
FACE_POINTS = 478  # MediaPipe Face Mesh with irises; points are named "0" .. "477"
FACE_NOSE_TIP = 1  # the face-mesh index of the nose tip
# MediaPipe pose landmark -> skeleton point where the two coincide (MediaPipe's pinky / index /
# thumb pose landmarks are the knuckles: the MCP joints, the thumb's second joint)
_POSE_FROM_SKELETON = {
    "NOSE": "nose", "LEFT_EYE": "left_eye", "RIGHT_EYE": "right_eye", "LEFT_EAR": "left_ear",
    "RIGHT_EAR": "right_ear", "LEFT_SHOULDER": "left_shoulder", "RIGHT_SHOULDER": "right_shoulder",
    "LEFT_ELBOW": "left_elbow", "RIGHT_ELBOW": "right_elbow", "LEFT_WRIST": "left_wrist",
    "RIGHT_WRIST": "right_wrist", "LEFT_PINKY": "left_pinky1", "RIGHT_PINKY": "right_pinky1",
    "LEFT_INDEX": "left_index1", "RIGHT_INDEX": "right_index1", "LEFT_THUMB": "left_thumb2",
    "RIGHT_THUMB": "right_thumb2", "LEFT_HIP": "left_hip", "RIGHT_HIP": "right_hip",
    "LEFT_KNEE": "left_knee", "RIGHT_KNEE": "right_knee", "LEFT_ANKLE": "left_ankle",
    "RIGHT_ANKLE": "right_ankle",
}  # fmt: skip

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


def _image(xyz: np.ndarray) -> np.ndarray:
    """Body-frame points (..., 3) [m] -> the holistic canvas (pixel column, row, depth)."""
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    return np.stack([CANVAS / 2 + SCALE * x, SCALE * (TOP - y), CANVAS / 2 - SCALE * z], axis=-1)


def holistic_pose(fk: FKResult, fps: float):
    """FK result -> a pose_format Pose in the MediaPipe Holistic layout (module docstring)."""
    from pose_format import Pose
    from pose_format.numpy.pose_body import NumPyPoseBody
    from pose_format.pose_header import PoseHeader, PoseHeaderComponent, PoseHeaderDimensions

    T = fk.positions.shape[0]
    body = np.zeros((T, len(POSE_POINTS), 3))
    body_conf = np.zeros((T, len(POSE_POINTS)))
    for i, name in enumerate(POSE_POINTS):
        if name in _POSE_FROM_SKELETON:
            body[:, i] = fk.joint(_POSE_FROM_SKELETON[name])
            body_conf[:, i] = 1.0
    face = np.zeros((T, FACE_POINTS, 3))
    face_conf = np.zeros((T, FACE_POINTS))
    face[:, FACE_NOSE_TIP] = fk.joint("nose")
    face_conf[:, FACE_NOSE_TIP] = 1.0
    hips = 0.5 * (fk.joint("left_hip") + fk.joint("right_hip"))  # (T, 3)
    world = (body - hips[:, None]) * np.array([1.0, -1.0, -1.0])  # MediaPipe world axes
    parts = [
        ("POSE_LANDMARKS", POSE_POINTS, POSE_LIMBS, _image(body), body_conf, (255, 0, 0)),
        ("FACE_LANDMARKS", [str(i) for i in range(FACE_POINTS)], (), _image(face), face_conf,
         (128, 0, 0)),
        ("LEFT_HAND_LANDMARKS", HAND_POINTS, HAND_LIMBS_MP, _image(fk.hand_keypoints("left")),
         np.ones((T, 21)), (0, 192, 0)),
        ("RIGHT_HAND_LANDMARKS", HAND_POINTS, HAND_LIMBS_MP, _image(fk.hand_keypoints("right")),
         np.ones((T, 21)), (0, 0, 192)),
        ("POSE_WORLD_LANDMARKS", POSE_POINTS, POSE_LIMBS, world, body_conf, (255, 0, 0)),
    ]  # fmt: skip
    components = [
        PoseHeaderComponent(name, list(points), list(limbs), [color] * max(1, len(limbs)), "XYZC")
        for name, points, limbs, _, _, color in parts
    ]
    dims = PoseHeaderDimensions(width=CANVAS, height=CANVAS, depth=CANVAS)
    header = PoseHeader(0.1, dims, components)
    xyz = np.concatenate([p[3] for p in parts], axis=1).astype(np.float32)  # (T, P, 3)
    conf = np.concatenate([p[4] for p in parts], axis=1).astype(np.float32)  # (T, P)
    xyz[conf == 0] = 0.0  # a point the skeleton cannot place has no coordinates either
    return Pose(header, NumPyPoseBody(fps=float(fps), data=xyz[:, None], confidence=conf[:, None]))


def write_pose(
    motion: Motion, path: str | Path, *, skeleton=None, layout_name: str = "holistic"
) -> Path:
    """Write ``motion`` as a ``.pose`` file: ``"holistic"`` (default, MediaPipe Holistic as
    sign.mt's files) or ``"compact"`` (12 body + 2 x 21 hand points in metres)."""
    if layout_name not in ("holistic", "compact"):
        raise ValueError(f"pose layout must be 'holistic' or 'compact', got {layout_name!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fk = (skeleton or BuiltinSkeleton()).forward(motion.data)
    pose = (
        holistic_pose(fk, motion.fps) if layout_name == "holistic" else pose_from_fk(fk, motion.fps)
    )
    with path.open("wb") as f:
        pose.write(f)
    return path


SMPLX_STYLES = ("amass", "smplx")


def write_smplx_npz(motion: Motion, path: str | Path, *, style: str = "amass") -> Path:
    """SMPL-X animation as an npz: the AMASS convention (default) or ``smplx``'s forward
    keywords (see the module docstring). Shapes (T, .) [rad]; zero root, translation, shape."""
    if style not in SMPLX_STYLES:
        raise ValueError(f"SMPL-X npz style must be one of {SMPLX_STYLES}, got {style!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    p = layout.to_smplx_params(motion.data)
    T = motion.data.shape[0]
    zeros3 = np.zeros((T, 3), dtype=np.float32)
    common = {
        "text": np.str_(motion.text),
        "flat_hand_mean": np.bool_(False),  # hand poses are relative to MANO's mean hand
        "expression": p["expression"],
    }
    if style == "amass":
        poses = np.concatenate(
            [p["root_pose"], p["body_pose"], p["jaw_pose"], zeros3, zeros3, p["lhand_pose"],
             p["rhand_pose"]], axis=1,
        )  # fmt: skip
        np.savez_compressed(
            path, poses=poses.astype(np.float32), trans=zeros3, betas=np.zeros(16, np.float32),
            gender=np.str_("neutral"), mocap_frame_rate=np.float32(motion.fps),
            mocap_framerate=np.float32(motion.fps), surface_model_type=np.str_("smplx"), **common,
        )  # fmt: skip
    else:
        np.savez_compressed(
            path, global_orient=p["root_pose"], body_pose=p["body_pose"],
            left_hand_pose=p["lhand_pose"], right_hand_pose=p["rhand_pose"],
            jaw_pose=p["jaw_pose"], leye_pose=zeros3, reye_pose=zeros3,
            betas=np.zeros((T, 10), np.float32), transl=zeros3, fps=np.float32(motion.fps),
            **common,
        )  # fmt: skip
    return path


def read_smplx_npz(path: str | Path) -> Motion:
    """Read an npz of :func:`write_smplx_npz` (either style) back to 133-D motion."""
    with np.load(path) as f:
        if "poses" in f:  # AMASS: root 3 | body 63 | jaw 3 | eyes 6 | left hand 45 | right 45
            poses = f["poses"]
            body, jaw = poses[:, 3:66], poses[:, 66:69]
            lhand, rhand = poses[:, 75:120], poses[:, 120:165]
            fps = float(f["mocap_frame_rate"] if "mocap_frame_rate" in f else f["mocap_framerate"])
        else:
            body, jaw = f["body_pose"], f["jaw_pose"]
            lhand, rhand = f["left_hand_pose"], f["right_hand_pose"]
            fps = float(f["fps"])
        data = layout.from_smplx_params(
            body_pose=body, lhand_pose=lhand, rhand_pose=rhand, jaw_pose=jaw,
            expression=f["expression"],
        )  # fmt: skip
        text = str(f["text"]) if "text" in f else ""
    return Motion(data, fps=fps, text=text)


def write_smplx_pkl(motion: Motion, root: str | Path, *, split: str = "test") -> Path:
    """SOKE's How2Sign layout for one clip (per-frame pickles + CSV); returns the CSV path."""
    from robostar_data.how2sign import write_split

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
