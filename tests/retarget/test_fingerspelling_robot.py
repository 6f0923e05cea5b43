"""The robot's right hand performs a fingerspelled word: every letter read from its fingertips."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.motion.fingerspelling import LETTERS, default_alphabet, insert
from robostar_retarget.letter_check import check_spelled_word, nearest_letters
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
    # T and M tuck the thumb between / under the fingers: the robot's capsule phalanges keep
    # apart (hand self-collision avoidance), so their thumb tip ends 2-3 cm from the target
    assert errors.mean() < 12.0 and errors.max() < 35.0, errors.round(1)
    seen = nearest_letters(retargeter, res, default_alphabet().poses)
    assert (np.array(seen) == np.array(LETTERS)).mean() >= 0.9
