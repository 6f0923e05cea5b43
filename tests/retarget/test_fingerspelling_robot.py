"""The robot's right hand performs a fingerspelled word: every letter read from its fingertips."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.motion.fingerspelling import LETTERS, default_alphabet, insert
from robostar_retarget.fingerspelling import check_spelled_word, letter_motion
from robostar_retarget.retargeter import Retargeter


@pytest.fixture(scope="module")
def retargeter() -> Retargeter:
    return Retargeter()


def test_streamed_alphabet_on_the_robot_hand(retargeter: Retargeter) -> None:
    """A-Z at 4 letters/s through the streaming retargeter: each letter's robot fingertips are
    near its human targets and nearer to them than to almost every other letter's."""
    rest = np.zeros((10, 133), np.float32)
    out, [(word, start)] = insert(rest, [("".join(LETTERS), 5)])
    holds = [(a + start, b + start) for a, b in word.holds]
    res = check_spelled_word(retargeter, out, list(word.symbols), holds, fps=24.0)
    assert [r.letter for r in res] == list(LETTERS)
    errors = np.array([r.mean_tip_error_mm for r in res])
    assert errors.mean() < 12.0 and errors.max() < 30.0, errors.round(1)
    solver = retargeter.hands["right"]
    tips = solver.hand.forward(np.stack([r.joints for r in res]))["points"][:, :, 3]
    poses = default_alphabet().poses
    kp = retargeter.targets(np.concatenate([letter_motion(poses[c]) for c in LETTERS])).hand[:, 1]
    targets = solver.keypoint_targets(kp)["points"][:, :, 2]  # (26, 5, 3) tip targets [m]
    dist = np.linalg.norm(tips[:, None] - targets[None], axis=-1).mean(-1)  # robot x letter
    assert (dist.argmin(axis=1) == np.arange(26)).mean() >= 0.9
