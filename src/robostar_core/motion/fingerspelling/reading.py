"""Reading fingerspelling back from a motion: the check of the tests and the benchmark."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.fingerspelling.alphabet import (
    LETTERS,
    MOVEMENT_LETTERS,
    FingerspellingAlphabet,
    default_alphabet,
)
from robostar_core.motion.fk import BuiltinSkeleton

__all__ = ["collapse_doubles", "letter_accuracy", "read_letters"]


def read_letters(
    data: np.ndarray,
    *,
    alphabet: FingerspellingAlphabet | None = None,
    still: float = 0.02,
    moving_m: float = 0.05,
    skeleton: BuiltinSkeleton | None = None,
) -> list[str]:
    """The letters a (T, 133) motion fingerspells, read from the right hand alone.

    A *hold* is a run of frames whose right-hand pose changes less than ``still`` [rad, norm
    of the 45-D change per frame]; each hold is classified as the nearest alphabet letter (the
    median frame's 45-D pose, Euclidean). A hold in which the right wrist travels more than
    ``moving_m`` [m] is a movement letter (J or Z, the nearer handshape), otherwise a static
    letter. Consecutive equal letters collapse into one (ASL slides a doubled letter).
    """
    alpha = alphabet if alphabet is not None else default_alphabet()
    x = np.asarray(data, np.float32)
    hand = x[:, layout.RIGHT_HAND].astype(np.float64)
    if len(hand) == 0:
        return []
    speed = np.r_[np.inf, np.linalg.norm(np.diff(hand, axis=0), axis=-1)]
    calm = (speed < still) | (np.r_[speed[1:], np.inf] < still)
    sk = skeleton if skeleton is not None else BuiltinSkeleton()
    wrist = sk.forward(x).joint("right_wrist")
    static = [c for c in LETTERS if c not in MOVEMENT_LETTERS]
    moving = sorted(MOVEMENT_LETTERS)
    P_static = np.stack([alpha.poses[c] for c in static])
    P_move = np.stack([alpha.poses[c] for c in moving])
    out: list[str] = []
    i, T = 0, len(hand)
    while i < T:
        if not calm[i]:
            i += 1
            continue
        j = i
        while j < T and calm[j]:
            j += 1
        mid = hand[(i + j - 1) // 2]
        travel = (
            float(np.linalg.norm(np.diff(wrist[i:j], axis=0), axis=-1).sum()) if j - i > 1 else 0.0
        )
        if travel > moving_m:
            out.append(moving[int(np.argmin(np.linalg.norm(P_move - mid, axis=1)))])
        else:
            out.append(static[int(np.argmin(np.linalg.norm(P_static - mid, axis=1)))])
        i = j
    return collapse_doubles(out)


def collapse_doubles(symbols: Iterable[str]) -> list[str]:
    """``symbols`` with runs of one letter collapsed (what :func:`read_letters` can see)."""
    out: list[str] = []
    for s in symbols:
        if not out or out[-1] != s:
            out.append(s)
    return out


def letter_accuracy(expected: Sequence[str], read: Sequence[str]) -> float:
    """Share of ``expected`` letters found in order in ``read`` (longest common subsequence
    over ``len(expected)``, minus extra letters read, floored at 0)."""
    a, b = list(expected), list(read)
    if not a:
        return 1.0 if not b else 0.0
    L = np.zeros((len(a) + 1, len(b) + 1), int)
    for i, ca in enumerate(a):
        for j, cb in enumerate(b):
            L[i + 1, j + 1] = L[i, j] + 1 if ca == cb else max(L[i, j + 1], L[i + 1, j])
    lcs = int(L[-1, -1])
    return max(0.0, (lcs - max(0, len(b) - lcs)) / len(a))
