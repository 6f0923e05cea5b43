"""Fingerspelling check: the 26 real ASL letters reproduced on the robot's right hand.

The letters come from the motion format's alphabet (``robostar_core.motion.fingerspelling``:
right-hand 45-D poses fitted to real MediaPipe landmarks of the ``spoken-to-signed``
lexicon). Each letter is posed on the built-in SMPL-X skeleton, its 21 hand keypoints are
palm-normalised and retargeted to the robot hand (:mod:`hand`), and the report gives, per
letter, the fingertip error after palm normalisation: the distance of each robot fingertip
to its per-phalanx-scaled human target in the palm frame [mm], plus the thumb-to-fingertip
pinch distances of human (scaled to the robot hand) and robot [mm], which show whether
contacts such as the O or F shapes are kept.

:func:`check_spelled_word` does the same for a fingerspelled *word* as the robot performs it:
the whole motion is retarget frame by frame (the streaming path, with the hand's velocity
limits), and each letter is scored at the last frame of its hold, when the hand should have
formed it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robostar_core.motion import layout
from robostar_retarget.errors import RobotModelError
from robostar_retarget.retargeter import Retargeter

FINGERS = ("thumb", "index", "middle", "ring", "pinky")


@dataclass
class LetterResult:
    """One letter. Distances in [mm]; arrays ordered thumb, index, middle, ring, pinky."""

    letter: str
    tip_error_mm: np.ndarray  # (5,)
    human_pinch_mm: np.ndarray  # (4,) thumb tip to index..pinky tips, scaled to the robot
    robot_pinch_mm: np.ndarray  # (4,)
    joints: np.ndarray  # (20,) robot hand angles [rad]

    @property
    def mean_tip_error_mm(self) -> float:
        """Mean fingertip error over the five fingers [mm]."""
        return float(self.tip_error_mm.mean())


def letter_motion(pose: np.ndarray) -> np.ndarray:
    """(45,) right-hand pose -> a (1, 133) frame (rest body, relaxed left hand, no face)."""
    x = np.zeros((1, layout.DIM), np.float32)
    x[0, layout.RIGHT_HAND] = np.asarray(pose, dtype=np.float32).reshape(45)
    return x


def check_letters(retargeter: Retargeter, poses: dict[str, np.ndarray]) -> dict[str, LetterResult]:
    """Retarget each letter's right-hand pose; see the module docstring.

    Raises:
        RobotModelError: the robot has no right hand.
    """
    if "right" not in retargeter.hands:
        raise RobotModelError("fingerspelling needs a 20-DoF right hand")
    letters = list(poses)
    data = np.concatenate([letter_motion(poses[c]) for c in letters])
    kp = retargeter.targets(data).hand[:, 1]  # (L, 21, 3) palm-normalised, right hand
    solver = retargeter.hands["right"]
    Q, C, E = solver.candidates(kp)  # letters are independent: best candidate each
    best, rows = C.argmin(axis=0), np.arange(len(letters))
    q, tip_err = Q[best, rows], E[best, rows]
    tips = solver.hand.forward(q)["points"][:, :, 3]
    results = _letter_results(letters, q, tips, tip_err, solver.keypoint_targets(kp))
    return {r.letter: r for r in results}


def check_spelled_word(
    retargeter: Retargeter,
    data: np.ndarray,
    symbols: list[str],
    holds: list[tuple[int, int]],
    *,
    fps: float,
) -> list[LetterResult]:
    """Retarget a (T, 133) motion frame by frame and score each letter of a fingerspelled word.

    Args:
        retargeter: the retargeter (reset here).
        data: the motion; ``holds[i]`` = ``(start, stop)`` frames of letter ``symbols[i]``.
        fps: its frame rate [frames/s].
    Returns:
        one :class:`LetterResult` per letter, at the last frame of its hold.
    Raises:
        RobotModelError: the robot has no right hand.
    """
    if "right" not in retargeter.hands:
        raise RobotModelError("fingerspelling needs a 20-DoF right hand")
    solver = retargeter.hands["right"]
    index = {n: i for i, n in enumerate(retargeter.spec.joint_names)}
    cols = [index[n] for n in solver.hand.joint_names]
    retargeter.reset()
    q = np.stack([r.positions for r in retargeter.retarget_frames(np.asarray(data), fps=fps)])
    frames = [stop - 1 for _, stop in holds]
    kp = retargeter.targets(np.asarray(data)[frames]).hand[:, 1]
    tgt = solver.keypoint_targets(kp)
    qh = q[frames][:, cols]
    tips = solver.hand.forward(qh)["points"][:, :, 3]
    err = np.linalg.norm(tips - tgt["points"][:, :, 2], axis=-1)  # [m]
    return _letter_results(list(symbols), qh, tips, err, tgt)


def _letter_results(
    letters: list[str], q: np.ndarray, tips: np.ndarray, tip_err: np.ndarray, tgt: dict
) -> list[LetterResult]:
    """Per letter: robot angles ``q`` (L, 20), fingertips ``tips`` (L, 5, 3) and their errors
    (L, 5) [m], human pinches from the keypoint targets ``tgt``."""
    robot_pinch = np.linalg.norm(tips[:, 1:] - tips[:, :1], axis=-1)
    human_pinch = np.linalg.norm(tgt["pinch"], axis=-1)
    return [
        LetterResult(
            letter=c,
            tip_error_mm=tip_err[i] * 1e3,
            human_pinch_mm=human_pinch[i] * 1e3,
            robot_pinch_mm=robot_pinch[i] * 1e3,
            joints=q[i],
        )
        for i, c in enumerate(letters)
    ]


def nearest_letters(
    retargeter: Retargeter, results: list[LetterResult], poses: dict[str, np.ndarray]
) -> list[str]:
    """The letter each result's robot hand shows: the one of ``poses`` whose fingertip targets
    (the human letter retargeted to the robot hand's proportions) are nearest its robot
    fingertips, mean distance over the five fingers."""
    solver = retargeter.hands["right"]
    letters = list(poses)
    kp = retargeter.targets(np.concatenate([letter_motion(poses[c]) for c in letters])).hand[:, 1]
    targets = solver.keypoint_targets(kp)["points"][:, :, 2]  # (L, 5, 3) tip targets [m]
    tips = solver.hand.forward(np.stack([r.joints for r in results]))["points"][:, :, 3]
    dist = np.linalg.norm(tips[:, None] - targets[None], axis=-1).mean(-1)  # result x letter
    return [letters[k] for k in dist.argmin(axis=1)]


def default_letter_poses() -> dict[str, np.ndarray]:
    """A-Z right-hand poses of the shipped ASL alphabet."""
    from robostar_core.motion.fingerspelling import default_alphabet

    return dict(default_alphabet().poses)
