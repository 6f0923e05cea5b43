"""Forward kinematics with the user's SMPL-X model files (the ``smplx`` package, torch).

The second backend of :mod:`robostar_core.motion.fk`'s ``Skeleton`` interface, beside the
built-in skeleton; it lives in the app because it needs torch, which the core never imports.
Pass it wherever a skeleton is accepted (``Retargeter(skeleton=...)``, ``evaluate.py
--smplx-model``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.errors import SkeletonModelError
from robostar_core.motion.fk import (
    FINGER_ORDER,
    LANDMARKS,
    SKELETON_JOINT_NAMES,
    FKResult,
    chain_rotations,
    full_pose_from_motion,
)
from robostar_core.motion.motion import check_motion_array
from robostar_core.motion.rotation import axis_angle_to_matrix
from robostar_core.motion.skeleton_rest import SMPLX_JOINT_NAMES

__all__ = ["SmplxSkeleton"]


# smplx output indices of the landmarks (order of vchoutas/smplx vertex_joint_selector.py)
_SMPLX_LANDMARK_OUTPUT_INDEX: Final = {
    "nose": 55,
    "right_eye": 56,
    "left_eye": 57,
    "right_ear": 58,
    "left_ear": 59,
    **{f"left_{f}_tip": 66 + i for i, f in enumerate(FINGER_ORDER)},
    **{f"right_{f}_tip": 71 + i for i, f in enumerate(FINGER_ORDER)},
}


class SmplxSkeleton:
    """FK through the ``smplx`` package and the user's SMPL-X model files.

    Args:
        model_dir: folder holding ``SMPLX_{GENDER}.{ext}`` (or its parent with a ``smplx/``
            subfolder), or the model file itself.
        gender: "neutral", "male" or "female".
        betas: optional (10,) fixed shape coefficients (default zeros).
        ext: model file extension, "npz" or "pkl".
        batch_size: frames per smplx forward call (memory bound).

    Uses ``use_pca=False, flat_hand_mean=False``, zero root orientation and translation.
    Positions are translated so that the pelvis joint is at the origin; rotations are the
    composed local rotations (including the model's MANO hand mean).
    Raises :class:`SkeletonModelError` when torch/smplx or the model file are missing.
    """

    def __init__(
        self,
        model_dir: str | Path,
        *,
        gender: str = "neutral",
        betas: np.ndarray | None = None,
        ext: str = "npz",
        batch_size: int = 512,
    ) -> None:
        try:
            import smplx
            import torch
        except ImportError as exc:
            raise SkeletonModelError(
                f"SmplxSkeleton needs the optional packages torch and smplx ({exc})"
            ) from None
        path = Path(model_dir)
        fname = f"SMPLX_{gender.upper()}.{ext}"
        if path.is_dir() and not (path / fname).exists() and (path / "smplx" / fname).exists():
            path = path / "smplx"
        target = path / fname if path.is_dir() else path
        if not target.exists():
            raise SkeletonModelError(f"SMPL-X model file not found: {target}")
        self._torch = torch
        self.batch_size = int(batch_size)
        try:
            self._model = smplx.SMPLX(
                str(path),
                gender=gender,
                ext=ext,
                use_pca=False,
                flat_hand_mean=False,
                num_betas=10,
                num_expression_coeffs=10,
                use_face_contour=False,
                batch_size=1,
            )
        except Exception as exc:  # smplx raises assorted errors on bad files
            raise SkeletonModelError(f"cannot load SMPL-X model {target}: {exc}") from None
        self._model.eval()
        b = np.zeros(10, np.float32) if betas is None else np.asarray(betas, np.float32)
        if b.shape != (10,):
            raise SkeletonModelError(f"betas must have shape (10,), got {b.shape}")
        self.betas = b
        self.parents = tuple(int(p) for p in self._model.parents.numpy())
        self.parents = (-1, *self.parents[1:])
        self.names: tuple[str, ...] = SKELETON_JOINT_NAMES
        self._hand_mean = {
            "left": self._model.left_hand_mean.detach().numpy().astype(np.float64),
            "right": self._model.right_hand_mean.detach().numpy().astype(np.float64),
        }
        self._lm_index = [_SMPLX_LANDMARK_OUTPUT_INDEX[n] for n in LANDMARKS]
        self._lm_parent = [SMPLX_JOINT_NAMES.index(p) for p, _ in LANDMARKS.values()]

    def forward(self, data: np.ndarray) -> FKResult:
        """(T, 133) motion -> :class:`FKResult` with J = 70 points (55 joints + 15 vertices)."""
        torch = self._torch
        data = check_motion_array(data, what="FK input")
        T = data.shape[0]
        params = layout.to_smplx_params(data)
        joints = np.empty((T, 55 + len(LANDMARKS), 3))
        with torch.no_grad():
            for s in range(0, T, self.batch_size):
                e = min(T, s + self.batch_size)
                n = e - s

                def t(a: np.ndarray, n: int = n, s: int = s, e: int = e) -> object:
                    return torch.as_tensor(np.ascontiguousarray(a[s:e]), dtype=torch.float32)

                out = self._model(
                    global_orient=torch.zeros(n, 3),
                    body_pose=t(params["body_pose"]),
                    left_hand_pose=t(params["lhand_pose"]),
                    right_hand_pose=t(params["rhand_pose"]),
                    jaw_pose=t(params["jaw_pose"]),
                    leye_pose=torch.zeros(n, 3),
                    reye_pose=torch.zeros(n, 3),
                    expression=t(params["expression"]),
                    betas=torch.as_tensor(self.betas).expand(n, 10),
                    transl=torch.zeros(n, 3),
                    return_verts=True,
                )
                j = out.joints.detach().numpy().astype(np.float64)
                joints[s:e, :55] = j[:, :55]
                joints[s:e, 55:] = j[:, self._lm_index]
        joints -= joints[:, :1]  # pelvis at the origin
        pose = full_pose_from_motion(data, add_hand_mean=False)
        pose[:, list(layout.LEFT_HAND_SMPLX_IDS)] += self._hand_mean["left"].reshape(15, 3)
        pose[:, list(layout.RIGHT_HAND_SMPLX_IDS)] += self._hand_mean["right"].reshape(15, 3)
        world = chain_rotations(axis_angle_to_matrix(pose), self.parents)
        rot = np.concatenate([world, world[:, self._lm_parent]], axis=1)
        return FKResult(positions=joints, rotations=rot, names=self.names)
