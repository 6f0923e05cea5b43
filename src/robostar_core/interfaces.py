"""Conversions between ROS messages and the library types, with validation.

The nodes are thin: they call these functions and nothing else touches message fields.
Every ``*_from_msg`` validates what it receives and raises :class:`InvalidMessageError`
(with the offending field named) instead of passing garbage on; a node logs the error and
drops the message. numpy only; the message classes are imported lazily.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robostar_core.errors import RobostarCoreError
from robostar_core.events import EventState
from robostar_core.motion import layout
from robostar_core.motion.errors import FingerspellingError
from robostar_core.motion.fingerspelling.alphabet import spelling
from robostar_core.pyramid import PyramidError, scale_lengths

__all__ = [
    "InvalidMessageError",
    "JointSample",
    "UtteranceTokens",
    "event_msg",
    "joint_sample_from_msg",
    "joint_state_msg",
    "motion_clip_msg",
    "motion_from_clip_msg",
    "pyramid_from_msg",
    "pyramid_msg",
    "spelled_word_fits",
    "stamp_to_seconds",
]

PARTS = layout.PARTS
MSG_PART_FIELDS = {
    "body": "body_tokens",
    "left_hand": "left_hand_tokens",
    "right_hand": "right_hand_tokens",
}
MAX_FRAMES = 24 * 600  # 10 minutes at 24 fps: anything longer is a malformed clip
MAX_SPELLED_WORDS = 8  # words fingerspelled per utterance (about 2 s each at 4 letters/s)
MAX_SPELLED_LETTERS = 64  # letters of one spelled word (16 s at 4 letters/s); digits count
# as the letters they are spelled with (7 -> S-E-V-E-N)


def spelled_word_fits(word: str) -> bool:
    """True if ``word`` spells 1 to :data:`MAX_SPELLED_LETTERS` letters and is no longer than
    that as written: what a SignTokens message may ask to fingerspell."""
    if len(word) > MAX_SPELLED_LETTERS:
        return False
    try:
        return len(spelling(word)) <= MAX_SPELLED_LETTERS
    except FingerspellingError:  # nothing to spell
        return False


class InvalidMessageError(RobostarCoreError, ValueError):
    """A received message is malformed; the message names the field and the problem."""


@dataclass
class UtteranceTokens:
    """The token pyramid of one utterance as it travels in SignTokens (paper sec. 3.1-3.2).

    ``tokens[part]`` holds all scales concatenated coarse -> fine, as in SignTokens: scale
    ``m`` occupies ``[offsets[m], offsets[m + 1])``. While streaming, the finest scale holds
    only its first ``finest_available`` tokens, and with wavefront decoding the coarser scales
    may be prefixes too: ``scale_available[m]`` tokens of scale m are present (``None``: every
    coarser scale complete). The complete message always holds every scale in full.
    """

    divisors: tuple[int, ...]  # temporal divisor d_m per scale, coarse -> fine
    scale_lengths: tuple[int, ...]  # L_m per scale [tokens]
    tokens: dict[str, np.ndarray]  # part -> (sum of present lengths,) int64 code ids
    vocab_sizes: dict[str, int]  # part -> K_p
    motion_fps: float = layout.DEFAULT_FPS  # [frames/s]
    frames_per_token: int = 4  # tokenizer temporal compression
    finest_available: int | None = None  # None = complete
    utterance_id: str = ""
    text: str = ""
    model_id: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    scale_available: tuple[int, ...] | None = None  # tokens present per scale; None = coarse full
    # words to fingerspell into the decoded motion: (word, frame of the decoded motion at
    # motion_fps before which it goes; the decoder may move it to a quiet frame nearby)
    spelled: tuple[tuple[str, int], ...] = ()
    text_received: float | None = None  # when the generator received the text [ROS time, s]

    def __post_init__(self) -> None:
        if self.finest_available is None:
            self.finest_available = self.scale_lengths[-1]
        if self.scale_available is not None:
            self.scale_available = tuple(int(n) for n in self.scale_available)
        self.spelled = tuple((str(w), int(f)) for w, f in self.spelled)
        self.validate()

    @property
    def present(self) -> tuple[int, ...]:
        """Tokens present per scale, coarse -> fine."""
        if self.scale_available is not None:
            return self.scale_available
        return (*self.scale_lengths[:-1], int(self.finest_available))

    @property
    def finest_length(self) -> int:
        return self.scale_lengths[-1]

    @property
    def complete(self) -> bool:
        return self.finest_available == self.finest_length

    @property
    def offsets(self) -> list[int]:
        """Start of each scale's present tokens in ``tokens[part]`` (and the end)."""
        out = [0]
        for n in self.present:
            out.append(out[-1] + n)
        return out

    def scale(self, m: int) -> dict[str, np.ndarray]:
        """Tokens of scale ``m`` (0 = coarsest) per part; while streaming, may be a prefix."""
        o = self.offsets
        return {p: self.tokens[p][o[m] : o[m + 1]] for p in PARTS}

    def finest(self) -> dict[str, np.ndarray]:
        """The finest-scale tokens available so far, per part: (finest_available,)."""
        return self.scale(len(self.scale_lengths) - 1)

    def validate(self) -> None:
        """Raise InvalidMessageError if lengths, divisors or ids are inconsistent."""
        M = len(self.scale_lengths)
        if M == 0 or len(self.divisors) != M:
            raise InvalidMessageError(
                f"scale_divisors {list(self.divisors)} and scale_lengths "
                f"{list(self.scale_lengths)} must be non-empty and of equal length"
            )
        L = self.scale_lengths[-1]
        if L < 1:
            raise InvalidMessageError(f"finest_length must be >= 1, got {L}")
        try:
            want = scale_lengths(L, self.divisors)
        except PyramidError as exc:
            raise InvalidMessageError(f"scale_divisors: {exc}") from None
        for d, n, w in zip(self.divisors, self.scale_lengths, want, strict=True):
            if n != w:
                raise InvalidMessageError(
                    f"scale length {n} for divisor {d} != max(1, ceil({L}/{d})) = {w}"
                )
        if not 0 <= self.finest_available <= L:
            raise InvalidMessageError(f"finest_available {self.finest_available} not in [0, {L}]")
        avail = self.scale_available
        if avail is not None:
            if len(avail) != M or avail[-1] != self.finest_available:
                raise InvalidMessageError(
                    f"scale_available {list(avail)} must give one count per scale, the last "
                    f"= finest_available {self.finest_available}"
                )
            if any(not 0 <= a <= n for a, n in zip(avail, self.scale_lengths, strict=True)):
                raise InvalidMessageError(
                    f"scale_available {list(avail)} exceeds the scale lengths "
                    f"{list(self.scale_lengths)}"
                )
            if self.complete and tuple(avail) != tuple(self.scale_lengths):
                raise InvalidMessageError("a complete pyramid must hold every scale in full")
        expected = sum(self.present)
        for p in PARTS:
            if p not in self.tokens:
                raise InvalidMessageError(f"missing token stream {p!r}")
            t = self.tokens[p]
            if t.ndim != 1 or t.shape[0] != expected:
                raise InvalidMessageError(
                    f"{MSG_PART_FIELDS[p]} has {t.shape[0] if t.ndim == 1 else t.shape} tokens, "
                    f"expected {expected} (present per scale: {list(self.present)})"
                )
            K = self.vocab_sizes[p]
            if t.size and (t.min() < 0 or t.max() >= K):
                raise InvalidMessageError(
                    f"{MSG_PART_FIELDS[p]} holds ids outside [0, {K}): "
                    f"min {int(t.min())}, max {int(t.max())}"
                )
        n_frames = L * self.frames_per_token
        if len(self.spelled) > MAX_SPELLED_WORDS:
            raise InvalidMessageError(
                f"{len(self.spelled)} spelled words, at most {MAX_SPELLED_WORDS} per utterance"
            )
        for word, frame in self.spelled:
            if not spelled_word_fits(word):
                raise InvalidMessageError(
                    f"spelled word {word[:80]!r} must spell 1 to {MAX_SPELLED_LETTERS} letters"
                )
            if not 0 <= frame <= n_frames:
                raise InvalidMessageError(
                    f"spelled_at_frames {frame} for {word!r} not in [0, {n_frames}] (the "
                    f"decoded motion's frames)"
                )


def pyramid_msg(pyr: UtteranceTokens, *, stamp: Any = None) -> Any:
    """UtteranceTokens -> robostar_msgs/SignTokens."""
    from robostar_msgs.msg import SignTokens

    msg = SignTokens()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.utterance_id = pyr.utterance_id
    msg.text = pyr.text
    msg.model_id = pyr.model_id
    msg.text_received = float(pyr.text_received or 0.0)
    msg.motion_fps = float(pyr.motion_fps)
    msg.frames_per_token = int(pyr.frames_per_token)
    msg.body_vocab_size = int(pyr.vocab_sizes["body"])
    msg.hand_vocab_size = int(pyr.vocab_sizes["left_hand"])
    msg.scale_divisors = [int(d) for d in pyr.divisors]
    msg.scale_lengths = [int(n) for n in pyr.scale_lengths]
    msg.finest_length = int(pyr.finest_length)
    msg.finest_available = int(pyr.finest_available)
    msg.complete = bool(pyr.complete)
    msg.scale_available = [] if pyr.scale_available is None else list(pyr.scale_available)
    for p, f in MSG_PART_FIELDS.items():
        setattr(msg, f, pyr.tokens[p].astype(np.uint16).tolist())
    msg.spelled_words = [w for w, _ in pyr.spelled]
    msg.spelled_at_frames = [int(f) for _, f in pyr.spelled]
    return msg


def _spelled_from_msg(msg: Any) -> tuple[tuple[str, int], ...]:
    words, frames = list(msg.spelled_words), list(msg.spelled_at_frames)
    if len(words) != len(frames):
        raise InvalidMessageError(
            f"spelled_words has {len(words)} entries but spelled_at_frames {len(frames)}"
        )
    return tuple(zip(words, (int(f) for f in frames), strict=True))


def pyramid_from_msg(msg: Any) -> UtteranceTokens:
    """robostar_msgs/SignTokens -> UtteranceTokens (validated)."""
    if not msg.motion_fps > 0 or not math.isfinite(msg.motion_fps):
        raise InvalidMessageError(f"motion_fps must be finite and > 0, got {msg.motion_fps}")
    if msg.frames_per_token < 1:
        raise InvalidMessageError(f"frames_per_token must be >= 1, got {msg.frames_per_token}")
    if not (math.isfinite(msg.text_received) and msg.text_received >= 0):
        raise InvalidMessageError(f"text_received must be finite and >= 0, got {msg.text_received}")
    if msg.body_vocab_size < 1 or msg.hand_vocab_size < 1:
        raise InvalidMessageError("vocab sizes must be >= 1")
    if msg.finest_length != (msg.scale_lengths[-1] if len(msg.scale_lengths) else 0):
        raise InvalidMessageError(
            f"finest_length {msg.finest_length} != last scale length {list(msg.scale_lengths)}"
        )
    pyr = UtteranceTokens(
        divisors=tuple(int(d) for d in msg.scale_divisors),
        scale_lengths=tuple(int(n) for n in msg.scale_lengths),
        tokens={p: np.asarray(getattr(msg, f), dtype=np.int64) for p, f in MSG_PART_FIELDS.items()},
        vocab_sizes={
            "body": int(msg.body_vocab_size),
            "left_hand": int(msg.hand_vocab_size),
            "right_hand": int(msg.hand_vocab_size),
        },
        motion_fps=float(msg.motion_fps),
        frames_per_token=int(msg.frames_per_token),
        finest_available=int(msg.finest_available),
        scale_available=tuple(int(n) for n in msg.scale_available) or None,
        utterance_id=msg.utterance_id,
        text=msg.text,
        model_id=msg.model_id,
        spelled=_spelled_from_msg(msg),
        text_received=float(msg.text_received) or None,
    )
    if bool(msg.complete) != pyr.complete:
        raise InvalidMessageError(
            f"complete={msg.complete} but finest_available={msg.finest_available} of "
            f"{msg.finest_length}"
        )
    return pyr


def motion_clip_msg(
    data: np.ndarray, fps: float, *, utterance_id: str = "", text: str = "", stamp: Any = None
) -> Any:
    """(T, 133) motion -> robostar_msgs/MotionClip."""
    from robostar_msgs.msg import MotionClip

    data = np.asarray(data, dtype=np.float32)
    if data.ndim != 2 or data.shape[1] != layout.DIM:
        raise InvalidMessageError(f"motion must be (T, {layout.DIM}), got {data.shape}")
    msg = MotionClip()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.utterance_id = utterance_id
    msg.text = text
    msg.fps = float(fps)
    msg.num_frames = int(data.shape[0])
    msg.dim = layout.DIM
    msg.data = data.reshape(-1).tolist()
    return msg


def motion_from_clip_msg(msg: Any) -> tuple[np.ndarray, float]:
    """robostar_msgs/MotionClip -> ((T, 133) float32 [rad], fps), validated."""
    if msg.dim != layout.DIM:
        raise InvalidMessageError(f"MotionClip.dim must be {layout.DIM}, got {msg.dim}")
    if not (msg.fps > 0 and math.isfinite(msg.fps)):
        raise InvalidMessageError(f"MotionClip.fps must be finite and > 0, got {msg.fps}")
    if not 1 <= msg.num_frames <= MAX_FRAMES:
        raise InvalidMessageError(
            f"MotionClip.num_frames {msg.num_frames} not in [1, {MAX_FRAMES}]"
        )
    data = np.asarray(msg.data, dtype=np.float32)
    if data.size != msg.num_frames * msg.dim:
        raise InvalidMessageError(
            f"MotionClip.data has {data.size} values, expected num_frames*dim = "
            f"{msg.num_frames * msg.dim}"
        )
    data = data.reshape(msg.num_frames, msg.dim)
    if not np.isfinite(data).all():
        bad = np.unique(np.nonzero(~np.isfinite(data))[0])
        raise InvalidMessageError(f"MotionClip.data has non-finite values in frames {bad[:10]}")
    return data, float(msg.fps)


@dataclass(frozen=True)
class JointSample:
    """One joint-state sample: names with positions [rad] and optional velocities [rad/s]."""

    stamp: float  # [s], ROS time
    names: tuple[str, ...]
    positions: np.ndarray  # (n,)
    velocities: np.ndarray | None  # (n,) or None
    efforts: np.ndarray | None = None  # (n,) [N m] or None


def stamp_to_seconds(stamp: Any) -> float:
    """builtin_interfaces/Time -> seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def joint_sample_from_msg(msg: Any, *, known: Sequence[str] | None = None) -> JointSample:
    """sensor_msgs/JointState -> JointSample, validated (lengths, finiteness, names)."""
    names = tuple(msg.name)
    n = len(names)
    if n == 0:
        raise InvalidMessageError("JointState has no joint names")
    if len(set(names)) != n:
        raise InvalidMessageError("JointState has duplicate joint names")
    pos = np.asarray(msg.position, dtype=np.float64)
    if pos.shape != (n,):
        raise InvalidMessageError(f"JointState.position has {pos.size} values for {n} names")
    vel = np.asarray(msg.velocity, dtype=np.float64) if len(msg.velocity) else None
    if vel is not None and vel.shape != (n,):
        raise InvalidMessageError(f"JointState.velocity has {vel.size} values for {n} names")
    eff = np.asarray(msg.effort, dtype=np.float64) if len(msg.effort) else None
    if eff is not None and eff.shape != (n,):
        raise InvalidMessageError(f"JointState.effort has {eff.size} values for {n} names")
    for label, arr in (("position", pos), ("velocity", vel), ("effort", eff)):
        if arr is not None and not np.isfinite(arr).all():
            raise InvalidMessageError(f"JointState.{label} has non-finite values")
    if known is not None:
        unknown = sorted(set(names) - set(known))
        if unknown:
            raise InvalidMessageError(f"JointState names unknown to this robot: {unknown[:8]}")
    return JointSample(stamp_to_seconds(msg.header.stamp), names, pos, vel, eff)


def joint_state_msg(
    names: Sequence[str],
    positions: np.ndarray,
    velocities: np.ndarray | None = None,
    efforts: np.ndarray | None = None,
    *,
    stamp: Any = None,
    frame_id: str = "",
) -> Any:
    """Arrays -> sensor_msgs/JointState."""
    from sensor_msgs.msg import JointState

    msg = JointState()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = np.asarray(positions, dtype=np.float64).tolist()
    if velocities is not None:
        msg.velocity = np.asarray(velocities, dtype=np.float64).tolist()
    if efforts is not None:
        msg.effort = np.asarray(efforts, dtype=np.float64).tolist()
    return msg


def event_msg(
    stage: str,
    state: EventState,
    *,
    utterance_id: str = "",
    text: str = "",
    detail: str = "",
    stamp: Any = None,
) -> Any:
    """A ``robostar_msgs/PipelineEvent`` of ``stage`` in ``state`` (every node's events).

    ``state`` is an :class:`~robostar_core.events.EventState` (an int of the same value is
    accepted and checked), so the message's ``state`` field is always one of its constants.
    """
    from robostar_msgs.msg import PipelineEvent

    ev = PipelineEvent(
        utterance_id=utterance_id,
        stage=stage,
        state=int(EventState(state)),
        text=text,
        detail=detail,
    )
    if stamp is not None:
        ev.header.stamp = stamp
    return ev
