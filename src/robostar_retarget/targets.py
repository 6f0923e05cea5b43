"""Human task-space targets for the robot: torso-centred frame, axis change, morphology scaling.

From the SMPL-X FK (``robostar_core.motion.fk``; SMPL-X body frame +y up, +x body-left,
+z forward) this module builds, per frame and side, in the **robot task space** (MuJoCo world
of the robot with the waist at zero: +x forward, +y left, +z up [m]):

* elbow and wrist position targets by per-segment direction-preserving scaling: the robot
  elbow target is the robot shoulder plus the robot upper-arm length along the human
  shoulder-to-elbow direction, the wrist target the elbow target plus the robot forearm
  length along the human elbow-to-wrist direction (human directions taken in the human torso
  frame, spine3);
* the wrist orientation target: the human wrist rotation relative to the torso, carried into
  the robot's palm convention (palm +z distal, +x palmar, +y radial on the right hand);
* palm-normalised hand keypoints: the 21 human hand points relative to the human wrist,
  in the wrist's own frame re-expressed on the robot palm axes (unscaled; the hand
  retargeter scales per phalanx).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import mujoco
import numpy as np

from robostar_retarget.errors import TargetShapeError
from robostar_retarget.robot import SIDES, RobotSpec

# robot axes from SMPL-X axes: x_r = z_s (forward), y_r = x_s (left), z_r = y_s (up)
C_ROBOT_FROM_SMPLX: Final = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
# Robot world-from-palm rotation that corresponds to a human wrist at its rest orientation
# (SMPL-X T-pose: arm along +-x_s, palm facing -y_s, thumb toward +z_s). Columns are the palm
# x (palmar), y, z (distal) axes in robot axes; the left palm's +y is ulnar (mirrored hand).
R_PALM_AT_HUMAN_REST: Final = {
    "left": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]),
    "right": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]]),
}


@dataclass
class ArmAnchors:
    """Robot quantities the targets are anchored to (robot task space, waist at zero).

    Attributes:
        shoulder: (2, 3) left/right shoulder site positions [m].
        torso_rotation: (3, 3) world-from-torso rotation of the robot torso site.
        upper_arm: (2,) shoulder-elbow lengths [m]; forearm: (2,) elbow-wrist lengths [m].
    """

    shoulder: np.ndarray
    torso_rotation: np.ndarray
    upper_arm: np.ndarray
    forearm: np.ndarray

    @classmethod
    def from_model(cls, model: mujoco.MjModel, spec: RobotSpec) -> ArmAnchors:
        """Anchors of ``model`` at q = 0 (clamped into range), read by site name."""
        data = mujoco.MjData(model)
        qpos = model.qpos0.copy()
        for n, lo, hi in zip(spec.joint_names, spec.lower, spec.upper, strict=True):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
            if jid >= 0:
                qpos[model.jnt_qposadr[jid]] = np.clip(0.0, lo, hi)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        shoulder = np.stack([data.site(spec.sites[f"{s}_shoulder"]).xpos.copy() for s in SIDES])
        if "torso" in spec.sites:
            R = data.site(spec.sites["torso"]).xmat.reshape(3, 3).copy()
        else:
            R = np.eye(3)
        seg = spec.segment_lengths
        return cls(
            shoulder=shoulder,
            torso_rotation=R,
            upper_arm=np.array([seg[f"{s}_upper_arm"] for s in SIDES]),
            forearm=np.array([seg[f"{s}_forearm"] for s in SIDES]),
        )


@dataclass
class HumanTargets:
    """Per-frame retargeting targets, sides ordered (left, right).

    Attributes:
        elbow: (T, 2, 3) elbow position targets, robot task space [m].
        wrist: (T, 2, 3) wrist position targets [m].
        wrist_rotation: (T, 2, 3, 3) world-from-palm orientation targets.
        hand: (T, 2, 21, 3) palm-normalised human hand keypoints [m] (wrist first, then
            thumb, index, middle, ring, pinky: 3 joints + tip each), or None (arms only).
        valid: (T,) False for frames to skip (non-finite input): the previous pose is held.
    """

    elbow: np.ndarray
    wrist: np.ndarray
    wrist_rotation: np.ndarray
    hand: np.ndarray | None = None
    valid: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.elbow = np.asarray(self.elbow, dtype=float)
        T = self.elbow.shape[0] if self.elbow.ndim == 3 else -1
        self.wrist = np.asarray(self.wrist, dtype=float)
        self.wrist_rotation = np.asarray(self.wrist_rotation, dtype=float)
        for name, arr, shape in (
            ("elbow", self.elbow, (T, 2, 3)),
            ("wrist", self.wrist, (T, 2, 3)),
            ("wrist_rotation", self.wrist_rotation, (T, 2, 3, 3)),
        ):
            if T < 1 or arr.shape != shape:
                raise TargetShapeError(
                    f"{name} must have shape (T>=1, ...) {shape}, got {arr.shape}"
                )
        if self.hand is not None:
            self.hand = np.asarray(self.hand, dtype=float)
            if self.hand.shape != (T, 2, 21, 3):
                raise TargetShapeError(
                    f"hand must have shape {(T, 2, 21, 3)}, got {self.hand.shape}"
                )
        finite = (
            np.isfinite(self.elbow).all(axis=(1, 2))
            & np.isfinite(self.wrist).all(axis=(1, 2))
            & np.isfinite(self.wrist_rotation).all(axis=(1, 2, 3))
        )
        if self.hand is not None:
            finite &= np.isfinite(self.hand).all(axis=(1, 2, 3))
        self.valid = finite if self.valid is None else (np.asarray(self.valid, bool) & finite)
        if self.valid.shape != (T,):
            raise TargetShapeError(f"valid must have shape {(T,)}, got {self.valid.shape}")

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.elbow.shape[0])

    def frame(self, t: int) -> HumanTargets:
        """The single-frame (T = 1) targets of frame ``t``."""
        return HumanTargets(
            elbow=self.elbow[t : t + 1],
            wrist=self.wrist[t : t + 1],
            wrist_rotation=self.wrist_rotation[t : t + 1],
            hand=None if self.hand is None else self.hand[t : t + 1],
            valid=self.valid[t : t + 1],
        )


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-9)


def targets_from_fk(fk: object, anchors: ArmAnchors, *, hands: bool = True) -> HumanTargets:
    """Build :class:`HumanTargets` from an FK result (``robostar_core.motion.fk``).

    Args:
        fk: an ``FKResult`` (``joint(name)``, ``wrist_rotation(side)``, ``torso_frame()``,
            ``hand_keypoints(side)``), positions in the SMPL-X body frame [m].
        anchors: the robot's shoulder positions, torso rotation and arm segment lengths.
        hands: also compute the palm-normalised hand keypoints.
    """
    C = C_ROBOT_FROM_SMPLX
    Tw = fk.torso_frame()  # (T, 4, 4) world-from-torso, SMPL-X axes
    R_t, p_t = Tw[:, :3, :3], Tw[:, :3, 3]
    R_world = anchors.torso_rotation @ C  # robot world from human-torso (SMPL-X axes)

    def in_torso(x: np.ndarray) -> np.ndarray:  # (T, 3) world -> torso coordinates
        return np.einsum("tji,tj->ti", R_t, x - p_t)

    T = Tw.shape[0]
    elbow = np.empty((T, 2, 3))
    wrist = np.empty((T, 2, 3))
    rot = np.empty((T, 2, 3, 3))
    hand = np.empty((T, 2, 21, 3)) if hands else None
    for i, side in enumerate(SIDES):
        S = in_torso(fk.joint(f"{side}_shoulder"))
        E = in_torso(fk.joint(f"{side}_elbow"))
        W = in_torso(fk.joint(f"{side}_wrist"))
        d_upper = _unit(E - S) @ R_world.T
        d_fore = _unit(W - E) @ R_world.T
        elbow[:, i] = anchors.shoulder[i] + anchors.upper_arm[i] * d_upper
        wrist[:, i] = elbow[:, i] + anchors.forearm[i] * d_fore
        R_w = fk.wrist_rotation(side)  # (T, 3, 3) world-from-wrist, SMPL-X axes
        R_rel = np.einsum("tji,tjk->tik", R_t, R_w)  # torso-from-wrist
        rot[:, i] = R_world @ R_rel @ C.T @ R_PALM_AT_HUMAN_REST[side]
        if hand is not None:
            kp = fk.hand_keypoints(side)  # (T, 21, 3)
            local = np.einsum("tji,tkj->tki", R_w, kp - kp[:, :1])  # wrist-local, SMPL-X axes
            hand[:, i] = local @ (R_PALM_AT_HUMAN_REST[side].T @ C).T
    return HumanTargets(elbow=elbow, wrist=wrist, wrist_rotation=rot, hand=hand)
