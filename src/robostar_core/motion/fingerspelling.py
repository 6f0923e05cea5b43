"""ASL fingerspelling in the 133-D motion format: a word becomes a letter-by-letter motion.

The alphabet (:class:`FingerspellingAlphabet`, shipped as ``assets/fingerspelling_ase.npz``)
holds one right-hand pose per letter A-Z, fitted to the MediaPipe hand landmarks of the ASL
fingerspelling lexicon of sign.mt's ``spoken-to-signed`` package
(``robostar_generator.data.synth.fingerspelling`` fits and rewrites it).

:class:`Fingerspeller` turns a word into frames:

- **Letters.** ``spelling(word)``: letters A-Z; the digits 0, 2, 6 and 9 use the letter of the
  same ASL handshape (0 = O, 2 = V, 6 = W, 9 = F, see Lifeprint's "ASL numbers" pages); the
  other digits, whose handshapes the alphabet data lacks, are spelled by name (3 -> T-H-R-E-E).
  Anything else (apostrophes, hyphens) is skipped.
- **Timing.** ``letters_per_second`` = 4 by default, the rate the DePaul University ASL
  project gives for fluent fingerspelling production and reception ("four characters per
  second", asl.cs.depaul.edu/fingerspelling.htm, after Wolfe et al. 2004). Each letter period
  is a hold of ``hold_fraction`` of it and a minimum-jerk handshape change to the next letter.
- **Place.** The right wrist sits beside the shoulder, palm forward and fingers up
  (:data:`FINGERSPELL_LOCATION`, forearm twist :data:`FINGERSPELL_TWIST`, wrist flexion
  :data:`FINGERSPELL_FLEXION`; the analytic arm IK of :mod:`robostar_core.motion.arm_ik`),
  drifting outward ``drift_m`` per letter as signers do.
- **Movement.** J (the I handshape) and Z (the index handshape) last ``movement_periods``
  letter periods, and both trace the printed letter *as the signer sees it* (the convention
  for a right-handed signer, see the American manual alphabet's description, e.g. Wikipedia):
  J moves the hand down and hooks it toward the midline (the signer's left) while the forearm
  supinates; Z draws its three strokes in the frontal plane, the first toward the signer's
  right. A doubled letter slides outward ``double_slide_m`` instead of being re-formed.
- **Everything else** (left arm and hand, collars, neck, head, face) comes from the frames the
  word is spliced between, interpolated across it, so the other hand keeps its place.

:func:`insert` splices a word into a whole motion, :class:`StreamSplicer` into a motion that
arrives in chunks (the retarget node), both with :func:`~robostar_core.motion.transition.
transition` in and out at a quiet frame near the requested one. :func:`read_letters` reads a
motion back (hold detection + nearest letter), the check used by the tests and the benchmark.
"""

from __future__ import annotations

import functools
import string
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.arm_ik import DEFAULT_ELBOW_HINT, solve_arm
from robostar_core.motion.errors import FingerspellingError
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_core.motion.transition import MAX_FRAMES as MAX_TRANSITION_FRAMES
from robostar_core.motion.transition import min_jerk, transition

__all__ = [
    "DIGIT_HANDSHAPES",
    "FINGERSPELL_FLEXION",
    "FINGERSPELL_LOCATION",
    "FINGERSPELL_TWIST",
    "LETTERS",
    "LETTERS_PER_SECOND",
    "MOVEMENT_LETTERS",
    "SHIPPED_ALPHABET",
    "Fingerspeller",
    "FingerspellingAlphabet",
    "FingerspellingTiming",
    "SpelledWord",
    "StreamSplicer",
    "default_alphabet",
    "insert",
    "read_letters",
    "spelling",
]

LETTERS = tuple(string.ascii_uppercase)
MOVEMENT_LETTERS = frozenset({"J", "Z"})
DIGIT_HANDSHAPES = {"0": "O", "2": "V", "6": "W", "9": "F"}
"""Digits whose ASL handshape is a letter's (Lifeprint, "ASL numbers")."""
DIGIT_NAMES = {
    "1": "ONE",
    "3": "THREE",
    "4": "FOUR",
    "5": "FIVE",
    "7": "SEVEN",
    "8": "EIGHT",
}
LETTERS_PER_SECOND = 4.0
"""Fluent ASL fingerspelling rate (DePaul University ASL project, after Wolfe et al. 2004)."""
FINGERSPELL_LOCATION = (-0.17, 0.34, 0.26)
"""Right wrist while fingerspelling [m], SMPL-X body frame (x = the body's left, y up,
z forward), pelvis at the origin: beside the right shoulder, in front."""
FINGERSPELL_TWIST = -1.4
"""Forearm pronation [rad] that turns the palm forward at :data:`FINGERSPELL_LOCATION`."""
FINGERSPELL_FLEXION = -0.75
"""Wrist extension [rad] that points the fingers up there (palm normal ~ +z, fingers ~ +y)."""
WORD_GAP_S = 0.2
"""Hold of the last letter between two fingerspelled words that follow each other [s]."""
SHIPPED_ALPHABET = Path(__file__).resolve().parent.parent / "assets" / "fingerspelling_ase.npz"

_RIGHT_ARM = {
    j: slice(3 * i, 3 * i + 3)
    for j in ("collar", "shoulder", "elbow", "wrist")
    for i in [layout.BODY_JOINT_NAMES.index(f"right_{j}")]
}


# --- the alphabet -----------------------------------------------------------------------------
@dataclass
class FingerspellingAlphabet:
    """Right-hand poses for A-Z fitted from real landmarks.

    Attributes:
        poses: letter -> (45,) right-hand pose (133-D convention: relative to the mean hand).
        rmse_mm: letter -> fit RMS error [mm].
        max_mm: letter -> largest point error [mm].
    """

    poses: dict[str, np.ndarray]
    rmse_mm: dict[str, float]
    max_mm: dict[str, float]

    @property
    def mean_rmse_mm(self) -> float:
        """Mean of the per-letter RMS errors [mm]."""
        return float(np.mean(list(self.rmse_mm.values())))

    def save(self, path: str | Path) -> None:
        """Write the alphabet to an ``.npz`` file."""
        np.savez(
            Path(path),
            letters=np.array(LETTERS),
            poses=np.stack([self.poses[c] for c in LETTERS]),
            rmse_mm=np.array([self.rmse_mm[c] for c in LETTERS]),
            max_mm=np.array([self.max_mm[c] for c in LETTERS]),
        )

    @classmethod
    def load(cls, path: str | Path) -> FingerspellingAlphabet:
        """Read a file written by :meth:`save`.

        Raises:
            FingerspellingError: the file is missing, unreadable or lacks a letter.
        """
        try:
            with np.load(Path(path)) as f:
                letters = [str(c) for c in f["letters"]]
                out = cls(
                    poses={c: f["poses"][i].astype(np.float32) for i, c in enumerate(letters)},
                    rmse_mm={c: float(f["rmse_mm"][i]) for i, c in enumerate(letters)},
                    max_mm={c: float(f["max_mm"][i]) for i, c in enumerate(letters)},
                )
        except (OSError, KeyError, ValueError) as exc:
            raise FingerspellingError(
                f"cannot read fingerspelling alphabet {path}: {exc}"
            ) from None
        missing = [c for c in LETTERS if c not in out.poses]
        if missing or any(p.shape != (45,) for p in out.poses.values()):
            raise FingerspellingError(f"{path}: letters {missing} missing or poses not (45,)")
        return out


@functools.cache
def default_alphabet() -> FingerspellingAlphabet:
    """The shipped A-Z alphabet (:data:`SHIPPED_ALPHABET`)."""
    return FingerspellingAlphabet.load(SHIPPED_ALPHABET)


def spelling(word: str) -> tuple[str, ...]:
    """The handshape symbols of ``word``: letters, the digits 0 2 6 9, other digits by name.

    Raises:
        FingerspellingError: ``word`` has no letter or digit.
    """
    out: list[str] = []
    for ch in str(word).upper():
        if ch in DIGIT_HANDSHAPES:
            out.append(ch)
        elif ch in DIGIT_NAMES:
            out.extend(DIGIT_NAMES[ch])
        elif "A" <= ch <= "Z":
            out.append(ch)
    if not out:
        raise FingerspellingError(f"cannot fingerspell {word!r}: no letter or digit")
    return tuple(out)


# --- spelling a word --------------------------------------------------------------------------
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
        transition_speed: fastest joint speed of the transitions into and out of a spelled
            word [rad/s] (7: below the Wuji hand's 8.1-13.6 rad/s joint velocity limits).
    """

    letters_per_second: float = LETTERS_PER_SECOND
    hold_fraction: float = 0.5
    movement_periods: float = 2.0
    drift_m: float = 0.012
    double_slide_m: float = 0.03
    movement_m: float = 0.06
    j_supination: float = 1.0
    transition_speed: float = 7.0

    def __post_init__(self) -> None:
        if not 0.5 <= self.letters_per_second <= 10.0:
            raise FingerspellingError(
                f"letters_per_second must be in [0.5, 10], got {self.letters_per_second}"
            )
        if not 0.1 <= self.hold_fraction <= 0.9:
            raise FingerspellingError(
                f"hold_fraction must be in [0.1, 0.9], got {self.hold_fraction}"
            )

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
        """Most frames splicing ``word`` adds (its letters and both transitions)."""
        hold, change, move = self.timing.frames(fps)
        symbols = spelling(word)
        n = sum(move if s in MOVEMENT_LETTERS else hold for s in symbols)
        return n + change * (len(symbols) - 1) + 2 * MAX_TRANSITION_FRAMES + 1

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
        n = 0
        slide = 0.0
        for i, sym in enumerate(symbols):
            pose = self.pose(sym).astype(np.float64)
            k = move if sym in MOVEMENT_LETTERS else hold
            u = (np.arange(k) + 0.5) / k
            off = np.zeros((k, 3))
            tw = np.zeros(k)
            if i > 0 and sym == symbols[i - 1]:  # a doubled letter slides outward
                off[:, 0] -= t.double_slide_m * min_jerk(u)
            if sym == "J":
                off[:, :2] += _j_path(u, t.movement_m)
                tw += t.j_supination * min_jerk(u)
            elif sym == "Z":
                off[:, :2] += _z_path(u, t.movement_m)
            base = -(t.drift_m * i + slide)
            off[:, 0] += base
            slide += t.double_slide_m if i > 0 and sym == symbols[i - 1] else 0.0
            holds.append((n, n + k))
            shapes.append(np.repeat(pose[None], k, axis=0))
            offsets.append(off)
            twists.append(tw)
            n += k
            if i + 1 < len(symbols):
                w = min_jerk(np.arange(1, change + 1) / (change + 1))[:, None]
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


# --- splicing ---------------------------------------------------------------------------------
def _quiet_frame(data: np.ndarray, target: int, radius: int) -> int:
    """The frame in ``[target - radius, target + radius]`` ∩ ``[1, T - 1]`` where the manual
    dimensions move least (a sign boundary); ``T`` when ``target >= T``."""
    T = len(data)
    if T < 2 or target >= T:
        return T
    lo, hi = max(1, target - radius), min(T - 1, target + radius)
    if lo > hi:
        return min(max(target, 1), T - 1)
    manual = data[:, : layout.RIGHT_HAND.stop]
    speed = np.linalg.norm(np.diff(manual, axis=0), axis=-1)  # speed[i]: frame i -> i + 1
    idx = np.arange(lo, hi + 1)
    around = speed[idx - 1] + speed[np.minimum(idx, len(speed) - 1)]
    cost = around + 1e-3 * np.abs(np.arange(lo, hi + 1) - target)  # nearest on a tie
    return lo + int(np.argmin(cost))


def _spliced(
    speller: Fingerspeller,
    words: Sequence[str],
    before: np.ndarray,
    after: np.ndarray | None,
    fps: float,
) -> tuple[np.ndarray, list[tuple[SpelledWord, int]]]:
    """Transition in + the spelled words + transition out (to ``after``, or back to
    ``before``); consecutive words are joined at the fingerspelling place by a hold of
    :data:`WORD_GAP_S` and a transition. Returns the frames and each word with its offset."""
    end = before if after is None else after
    v = speller.timing.transition_speed
    sk = speller.skeleton
    frames: list[np.ndarray] = []
    placed: list[tuple[SpelledWord, int]] = []
    prev, n = before, 0
    for k, word in enumerate(words):
        spelled = speller.spell(word, fps=fps, base_from=prev if k else before, base_to=end)
        if k:  # the pause between two spelled words
            gap = np.repeat(prev[None], max(1, round(WORD_GAP_S * fps)), axis=0)
            frames.append(gap.astype(np.float32))
            n += len(gap)
        join = transition(prev, spelled.data[0], fps=fps, skeleton=sk, max_speed=v)
        frames.append(join)
        n += len(join)
        placed.append((spelled, n))
        frames.append(spelled.data)
        n += len(spelled.data)
        prev = spelled.data[-1]
    frames.append(transition(prev, end, fps=fps, skeleton=sk, max_speed=v))
    if after is None:
        frames.append(before[None].astype(np.float32))  # end where the motion ended
    return np.concatenate(frames), placed


def insert(
    data: np.ndarray,
    words: Iterable[tuple[str, int]],
    *,
    fps: float = layout.DEFAULT_FPS,
    speller: Fingerspeller | None = None,
    snap_s: float = 0.25,
) -> tuple[np.ndarray, list[tuple[SpelledWord, int]]]:
    """Splice fingerspelled ``(word, frame)`` pairs into a whole (T, 133) motion.

    Each word goes in before the quietest frame within ``snap_s`` of its frame (a frame at or
    past the end appends it); words planned at the same frame are spelled one after the other
    without leaving the fingerspelling place. Returns the new motion and, per word, its
    :class:`SpelledWord` and the frame where its first letter starts in the new motion.
    """
    splicer = StreamSplicer(words, fps=fps, speller=speller, snap_s=snap_s)
    out = np.concatenate([splicer.push(np.asarray(data, np.float32)), splicer.finish()])
    return out, splicer.placed


@dataclass
class _Pending:
    word: str
    at: int


class StreamSplicer:
    """Splice fingerspelled words into a motion that arrives in chunks (causal).

    ``push(frames)`` returns the frames that are final; a pending word holds back the frames
    from ``at - snap`` on until the frames up to ``at + snap`` are in, so that its splice
    point can be chosen (:func:`insert` documents the rule). ``finish()`` flushes the rest
    (words planned past the end are appended there).

    Args:
        words: ``(word, frame)`` pairs, frames of the incoming motion.
        fps: frame rate of the incoming motion [frames/s].
        speller: the :class:`Fingerspeller` (default: shipped alphabet, default timing).
        snap_s: how far a splice point may move to a quiet frame [s].
    """

    def __init__(
        self,
        words: Iterable[tuple[str, int]],
        *,
        fps: float = layout.DEFAULT_FPS,
        speller: Fingerspeller | None = None,
        snap_s: float = 0.25,
    ) -> None:
        self.fps = float(fps)
        self.speller = speller if speller is not None else Fingerspeller()
        self.snap = max(0, round(snap_s * self.fps))
        self._pending = sorted(
            (_Pending(str(w), max(0, int(f))) for w, f in words), key=lambda p: p.at
        )
        for p in self._pending:
            spelling(p.word)  # fail at once, not mid-stream
        self._frames: list[np.ndarray] = []  # every input frame so far (for the snap window)
        self._next = 0  # next input frame to emit
        self._out = 0  # frames emitted so far
        self.placed: list[tuple[SpelledWord, int]] = []

    def _all(self) -> np.ndarray:
        return (
            np.concatenate(self._frames) if self._frames else np.zeros((0, layout.DIM), np.float32)
        )

    def _emit(self, data: np.ndarray, final: bool) -> np.ndarray:
        out: list[np.ndarray] = []
        T = len(data)
        while self._pending:
            p = self._pending[0]
            if not final and p.at + self.snap + 2 > T:
                break  # the window around the splice point is not complete yet
            s = _quiet_frame(data, p.at, self.snap)
            s = max(s, self._next, 1) if T else 0
            s = min(s, T)
            out.append(data[self._next : s])
            self._out += s - self._next
            self._next = s
            before = data[s - 1] if s >= 1 else np.zeros(layout.DIM, np.float32)
            after = data[s] if s < T else None
            group = [q.word for q in self._pending if q.at == p.at]  # adjacent in the sentence
            frames, placed = _spliced(self.speller, group, before, after, self.fps)
            self.placed += [(w, self._out + offset) for w, offset in placed]
            out.append(frames)
            self._out += len(frames)
            del self._pending[: len(group)]
        hold_from = T if final or not self._pending else self._pending[0].at - self.snap
        limit = min(T, max(self._next, hold_from))
        out.append(data[self._next : limit])
        self._out += limit - self._next
        self._next = limit
        return np.concatenate(out) if out else np.zeros((0, layout.DIM), np.float32)

    def push(self, frames: np.ndarray) -> np.ndarray:
        """Feed (k, 133) new frames; returns the frames that are final now."""
        frames = np.asarray(frames, np.float32).reshape(-1, layout.DIM)
        if len(frames):
            self._frames = [self._all(), frames]
        return self._emit(self._all(), final=False)

    def finish(self) -> np.ndarray:
        """No more frames: the rest, with every word still pending."""
        return self._emit(self._all(), final=True)


# --- reading fingerspelling back --------------------------------------------------------------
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
    P_static = np.stack([alpha.poses[c] for c in static])
    P_move = np.stack([alpha.poses[c] for c in sorted(MOVEMENT_LETTERS)])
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
            letter = sorted(MOVEMENT_LETTERS)[int(np.argmin(np.linalg.norm(P_move - mid, axis=1)))]
        else:
            letter = static[int(np.argmin(np.linalg.norm(P_static - mid, axis=1)))]
        if not out or out[-1] != letter:
            out.append(letter)
        i = j
    return out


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


def spellable(word: str) -> bool:
    """True if ``word`` has a letter or a digit."""
    return any(c.isascii() and c.isalnum() for c in str(word))
