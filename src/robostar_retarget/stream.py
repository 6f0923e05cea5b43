"""Sentences retargeted frame by frame as their motion arrives, and the token decoder.

:class:`SentenceRetargeter` is the retarget function :class:`~robostar_retarget.service.
RetargetService` calls for each decoded chunk: causal (one frame at a time, the QP warm-started
from the previous frame), and each new sentence blends from where the robot will be when it
starts: the last pose scheduled while an earlier sentence is still to be played, else the
latest measured pose (else the last reference returned). :func:`load_stream_decoder` builds
the streaming token decoder of a tokenizer checkpoint (the generator's tokenizer, the one
allowed import of the generator).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robostar_core.motion import Motion

__all__ = ["SentenceRetargeter", "load_stream_decoder"]


class SentenceRetargeter:
    """Frame-by-frame retargeting with a blend from the robot's pose at each sentence start.

    Args:
        retargeter: a :class:`~robostar_retarget.retargeter.Retargeter`.
        joint_names: its joint order (the order of every returned row).
        scheduled_end: the last pose of the schedule while references of an earlier sentence
            are still to be played, else ``None``
            (:meth:`~robostar_retarget.schedule.ReferenceScheduler.last_pose`): a sentence
            queued behind another starts where that one ends, not where the robot is while it
            still performs it (nor where a sentence dropped since would have ended).
    """

    def __init__(
        self,
        retargeter: Any,
        joint_names: Sequence[str],
        *,
        scheduled_end: Callable[[], np.ndarray | None] | None = None,
    ) -> None:
        self.retargeter = retargeter
        self.joint_names = tuple(joint_names)
        self.scheduled_end = scheduled_end
        self.last: np.ndarray | None = None  # (n,) last reference returned [rad]
        self.measured: np.ndarray | None = None  # (n,) latest measured pose [rad]

    def measure(self, names: Sequence[str], positions: np.ndarray) -> bool:
        """Keep a measured pose (any joint order) if it covers every joint; True if kept."""
        index = {n: i for i, n in enumerate(names)}
        if not all(n in index for n in self.joint_names):
            return False
        self.measured = np.asarray(positions, dtype=float)[[index[n] for n in self.joint_names]]
        return True

    def __call__(self, motion: Motion, first: bool) -> np.ndarray:
        """Joint positions (T, n) [rad] for the frames of ``motion``; ``first``: the chunk
        starts a new sentence (warm start and blend from the measured or last pose)."""
        if first:
            start = None if self.scheduled_end is None else self.scheduled_end()
            if start is None:
                start = self.measured if self.measured is not None else self.last
            self.retargeter.reset(blend_from=start)
        q = np.stack(
            [r.positions for r in self.retargeter.retarget_frames(motion.data, fps=motion.fps)]
        )
        self.last = q[-1].copy()
        return q


def load_stream_decoder(
    path: str | Path, *, device: str = "cpu"
) -> tuple[Callable[[], Any], dict[str, int]]:
    """A factory of streaming token decoders (one per utterance) for the tokenizer at
    ``path``, and the tokenizer's vocabulary sizes per part."""
    from robostar_generator.tokenizer import MotionTokenizer, StreamingDecoder

    tokenizer = MotionTokenizer.load(Path(path), device=device).eval()
    return (lambda: StreamingDecoder(tokenizer)), dict(tokenizer.vocab_sizes)
