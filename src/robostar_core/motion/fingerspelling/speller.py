"""Spelling a word: the right arm and hand of ASL fingerspelling, letter by letter.

- **Timing.** ``letters_per_second`` = 4 by default, the rate the DePaul University ASL
  project gives for fluent fingerspelling production and reception ("four characters per
  second", asl.cs.depaul.edu/fingerspelling.htm, after Wolfe et al. 2004). Each letter period
  is a hold of ``hold_fraction`` of it and a minimum-jerk handshape change to the next letter.
- **Place.** The right wrist sits beside the shoulder, palm forward and fingers up
  (:data:`FINGERSPELL_LOCATION`, forearm twist :data:`FINGERSPELL_TWIST`, wrist flexion
  :data:`FINGERSPELL_FLEXION`; the analytic arm IK of :mod:`robostar_core.motion.arm_ik`),
  drifting outward ``drift_m`` per letter as signers do.
- **Movement.** J and Z last ``movement_periods`` letter periods, and both trace the printed
  letter *as the signer sees it* (the convention for a right-handed signer, see the American
  manual alphabet's description, e.g. Wikipedia): J moves the hand down and hooks it toward
  the midline (the signer's left) while the forearm supinates; Z draws its three strokes in
  the frontal plane, the first toward the signer's right. A doubled letter slides outward
  ``double_slide_m`` instead of being re-formed.
- **Everything else** (left arm and hand, collars, neck, head, face) comes from the frames the
  word is spliced between, interpolated across it, so the other hand keeps its place.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.arm_ik import DEFAULT_ELBOW_HINT, solve_arm
from robostar_core.motion.errors import FingerspellingError
from robostar_core.motion.fingerspelling.alphabet import (
    DIGIT_HANDSHAPES,
    MOVEMENT_LETTERS,
    FingerspellingAlphabet,
    default_alphabet,
    spelling,
)
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_core.motion.transition import max_frames as max_transition_frames
from robostar_core.motion.transition import min_jerk

__all__ = [
    "FINGERSPELL_FLEXION",
    "FINGERSPELL_LOCATION",
    "FINGERSPELL_TWIST",
    "LETTERS_PER_SECOND",
    "Fingerspeller",
    "FingerspellingTiming",
    "SpelledWord",
]

LETTERS_PER_SECOND = 4.0
"""Fluent ASL fingerspelling rate (DePaul University ASL project, after Wolfe et al. 2004)."""
FINGERSPELL_LOCATION = (-0.17, 0.34, 0.26)
"""Right wrist while fingerspelling [m], SMPL-X body frame (x = the body's left, y up,
z forward), pelvis at the origin: beside the right shoulder, in front."""
FINGERSPELL_TWIST = -1.4
"""Forearm pronation [rad] that turns the palm forward at :data:`FINGERSPELL_LOCATION`."""
FINGERSPELL_FLEXION = -0.75
"""Wrist extension [rad] that points the fingers up there (palm normal ~ +z, fingers ~ +y)."""

_RIGHT_ARM = {
    j: slice(3 * i, 3 * i + 3)
    for j in ("collar", "shoulder", "elbow", "wrist")
    for i in [layout.BODY_JOINT_NAMES.index(f"right_{j}")]
}


@dataclass(frozen=True)
class FingerspellingTiming:
    """Timing and placement of fingerspelling.

    Attributes:
        letters_per_second: letter rate (:data:`LETTERS_PER_SECOND`) [1/s].
        hold_fraction: share of each letter period the handshape is held (the rest is the
            minimum-jerk change to the next letter).
        movement_periods: letter periods taken by J and Z (their movement happens in the hold).
        drift_m: outward drift of the wrist per letter [m].
        double_slide_m: outward slide of a doubled letter [m].
        movement_m: size of the J hook and of the Z strokes [m].
        j_supination: forearm supination over the J [rad].
        transition_speed: fastest speed of any 133-D joint angle in the transitions into and
            out of a spelled word [rad/s] (7, a little below the Wuji hand's 8.1-13.6 rad/s
            joint velocity limits; the retargeter still applies the robot's own limits).
        word_gap_s: hold of the last letter between two words spelled one after the other
            [s].
    """

    letters_per_second: float = LETTERS_PER_SECOND
    hold_fraction: float = 0.5
    movement_periods: float = 2.0
    drift_m: float = 0.012
    double_slide_m: float = 0.03
    movement_m: float = 0.06
    j_supination: float = 1.0
    transition_speed: float = 7.0
    word_gap_s: float = 0.2

    def __post_init__(self) -> None:
        if not 0.5 <= self.letters_per_second <= 10.0:
            raise FingerspellingError(
                f"letters_per_second must be in [0.5, 10], got {self.letters_per_second}"
            )
        if not 0.1 <= self.hold_fraction <= 0.9:
            raise FingerspellingError(
                f"hold_fraction must be in [0.1, 0.9], got {self.hold_fraction}"
            )

    def gap_frames(self, fps: float) -> int:
        """Frames of the pause between two words spelled one after the other."""
        return max(1, round(self.word_gap_s * fps))

    def frames(self, fps: float) -> tuple[int, int, int]:
        """(hold, change, movement-letter hold) frame counts at ``fps``."""
        period = fps / self.letters_per_second
        hold = max(1, round(period * self.hold_fraction))
        change = max(1, round(period) - hold)
        move = max(hold + 1, round(period * self.movement_periods) - change)
        return hold, change, move


@dataclass
class SpelledWord:
    """One fingerspelled word.

    Attributes:
        word: the word as given.
        symbols: its handshape symbols (:func:`spelling`).
        data: (T, 133) frames at ``fps`` (no transition in or out).
        holds: per symbol, the ``(start, stop)`` frames of its hold in ``data``.
        fps: frame rate [frames/s].
    """

    word: str
    symbols: tuple[str, ...]
    data: np.ndarray
    holds: list[tuple[int, int]]
    fps: float


def _z_path(u: np.ndarray, size: float) -> np.ndarray:
    """(n, 2) frontal-plane offsets (x = the signer's left, y up) of a Z as the signer sees it:
    top stroke to the signer's right (-x), diagonal down to the left, bottom stroke right."""
    corners = np.array([[0.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [-1.0, -1.0]]) * size
    s = np.clip(u, 0.0, 1.0) * 3.0
    k = np.minimum(s.astype(int), 2)
    w = min_jerk(s - k)[:, None]
    return (1 - w) * corners[k] + w * corners[k + 1]


def _j_path(u: np.ndarray, size: float) -> np.ndarray:
    """(n, 2) offsets of the J: down, then a hook toward the midline (x = the signer's left)."""
    u = min_jerk(np.clip(u, 0.0, 1.0))
    down = -size * np.minimum(u / 0.6, 1.0)
    hook = np.clip((u - 0.6) / 0.4, 0.0, 1.0)
    x = 0.5 * size * np.sin(0.5 * np.pi * hook)
    y = down + 0.25 * size * hook**2
    return np.stack([x, y], axis=-1)


class Fingerspeller:
    """Words -> right-arm and right-hand frames of ASL fingerspelling (see the module docstring).

    Args:
        alphabet: letter poses (default: the shipped alphabet).
        timing: rate and placement.
        location, twist, flexion: wrist place [m] and orientation [rad] (module constants).
        elbow_hint: preferred elbow direction of the arm IK (left-arm convention).
    """

    def __init__(
        self,
        alphabet: FingerspellingAlphabet | None = None,
        *,
        timing: FingerspellingTiming | None = None,
        location: Sequence[float] = FINGERSPELL_LOCATION,
        twist: float = FINGERSPELL_TWIST,
        flexion: float = FINGERSPELL_FLEXION,
        elbow_hint: Sequence[float] = DEFAULT_ELBOW_HINT,
    ) -> None:
        self.alphabet = alphabet if alphabet is not None else default_alphabet()
        self.timing = timing if timing is not None else FingerspellingTiming()
        self.location = np.asarray(location, dtype=np.float64)
        self.twist = float(twist)
        self.flexion = float(flexion)
        self.elbow_hint = np.asarray(elbow_hint, dtype=np.float64)
        self.skeleton = BuiltinSkeleton()

    def pose(self, symbol: str) -> np.ndarray:
        """(45,) right-hand pose of a handshape symbol (a letter or 0/2/6/9)."""
        return self.alphabet.poses[DIGIT_HANDSHAPES.get(symbol, symbol)]

    def max_frames(self, word: str, *, fps: float = layout.DEFAULT_FPS) -> int:
        """Most frames splicing ``word`` adds: its letters, the transition into it, the pause
        before it when it follows another word, and the transition out (an upper bound)."""
        hold, change, move = self.timing.frames(fps)
        symbols = spelling(word)
        n = sum(move if s in MOVEMENT_LETTERS else hold for s in symbols)
        n += change * (len(symbols) - 1)
        return n + 2 * max_transition_frames(fps) + self.timing.gap_frames(fps) + 1

    def spell(
        self,
        word: str,
        *,
        fps: float = layout.DEFAULT_FPS,
        base_from: np.ndarray | None = None,
        base_to: np.ndarray | None = None,
    ) -> SpelledWord:
        """Fingerspell ``word``; the dimensions it does not drive go from ``base_from`` to
        ``base_to`` (133,) across it (default: the zero pose, and ``base_from``).

        Raises:
            FingerspellingError: nothing to spell in ``word``.
        """
        symbols = spelling(word)
        hold, change, move = self.timing.frames(fps)
        t = self.timing
        shapes: list[np.ndarray] = []
        offsets: list[np.ndarray] = []  # (n, 3) wrist offsets from the location [m]
        twists: list[np.ndarray] = []
        holds: list[tuple[int, int]] = []
        w = min_jerk(np.arange(1, change + 1) / (change + 1))[:, None]  # handshape changes
        n = 0
        slide = 0.0  # outward slides of the doubled letters so far [m]
        for i, sym in enumerate(symbols):
            pose = self.pose(sym).astype(np.float64)
            doubled = i > 0 and sym == symbols[i - 1]
            k = move if sym in MOVEMENT_LETTERS else hold
            u = (np.arange(k) + 0.5) / k
            off = np.zeros((k, 3))
            off[:, 0] = -(t.drift_m * i + slide)
            tw = np.zeros(k)
            if doubled:  # a doubled letter slides outward
                off[:, 0] -= t.double_slide_m * min_jerk(u)
                slide += t.double_slide_m
            if sym == "J":
                off[:, :2] += _j_path(u, t.movement_m)
                tw += t.j_supination * min_jerk(u)
            elif sym == "Z":
                off[:, :2] += _z_path(u, t.movement_m)
            holds.append((n, n + k))
            shapes.append(np.repeat(pose[None], k, axis=0))
            offsets.append(off)
            twists.append(tw)
            n += k
            if i + 1 < len(symbols):
                nxt = self.pose(symbols[i + 1]).astype(np.float64)
                shapes.append((1 - w) * pose + w * nxt)
                nxt_x = -(t.drift_m * (i + 1) + slide)
                offsets.append((1 - w) * off[-1] + w * np.array([nxt_x, 0.0, 0.0]))
                twists.append((1 - w[:, 0]) * tw[-1])
                n += change
        shape = np.concatenate(shapes)
        pos = self.location + np.concatenate(offsets)
        twist = self.twist + np.concatenate(twists)
        T = shape.shape[0]
        a = np.zeros(layout.DIM) if base_from is None else np.asarray(base_from, np.float64)
        b = a if base_to is None else np.asarray(base_to, np.float64)
        v = (np.arange(T) + 1.0) / (T + 1.0)
        data = (1 - v)[:, None] * a + v[:, None] * b
        collar = data[:, _RIGHT_ARM["collar"]]
        ik = solve_arm(
            pos, side="right", twist=twist, flexion=self.flexion, elbow_hint=self.elbow_hint,
            collar=collar,
        )  # fmt: skip
        for joint in ("shoulder", "elbow", "wrist"):
            data[:, _RIGHT_ARM[joint]] = ik[joint]
        data[:, layout.RIGHT_HAND] = shape
        return SpelledWord(str(word), symbols, data.astype(np.float32), holds, float(fps))
