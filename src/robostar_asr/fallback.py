"""Domain recogniser with a generic fallback for open speech, chosen by confidence.

The adapted LM knows the corpus' sentences; on speech outside that domain it forces domain
words onto the audio, and its word posteriors drop. ``FallbackRecognizer`` decodes with the
primary (adapted) recogniser and, when the primary's confidence (mean word posterior) is
below ``threshold``, also with the fallback (generic LM); the fallback's transcript wins
only if its confidence exceeds the primary's by more than ``margin``.

Streaming feeds both recognisers while the speaker talks (about twice the CPU of one), so
the choice at the end costs only the two final passes.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from robostar_asr.recognizer import Timing, Transcript, check_audio

__all__ = ["FallbackRecognizer"]


class FallbackRecognizer:
    """``Recognizer`` + ``StreamingRecognizer`` choosing between two recognisers.

    Args:
        primary: the domain recogniser (its result is kept when it is confident).
        fallback: the open-speech recogniser.
        threshold: primary confidence at or above which the fallback is not consulted.
        margin: how much more confident the fallback must be to win.
    """

    def __init__(self, primary, fallback, *, threshold: float = 0.6, margin: float = 0.1) -> None:
        self.primary = primary
        self.fallback = fallback
        self.threshold = threshold
        self.margin = margin
        self.n_fallback = 0  # utterances where the fallback's transcript was chosen

    def _choose(self, p: Transcript, f: Transcript | None) -> Transcript:
        if f is None:
            return dataclasses.replace(p, source="primary")
        pc = p.confidence if p.text and p.confidence is not None else 0.0
        fc = f.confidence if f.text and f.confidence is not None else 0.0
        timing = Timing(
            p.timing.audio_s, p.timing.decode_s + f.timing.decode_s,
            p.timing.finish_s + f.timing.finish_s,
        )  # fmt: skip
        if fc > pc + self.margin:
            self.n_fallback += 1
            return dataclasses.replace(f, timing=timing, source="fallback")
        return dataclasses.replace(p, timing=timing, source="primary")

    def _confident(self, t: Transcript) -> bool:
        return bool(t.text) and t.confidence is not None and t.confidence >= self.threshold

    def transcribe(self, audio: np.ndarray) -> Transcript:
        x = check_audio(audio)
        p = self.primary.transcribe(x)
        if self._confident(p) or x.size == 0:
            return self._choose(p, None)
        return self._choose(p, self.fallback.transcribe(x))

    def start(self) -> None:
        self.primary.start()
        self.fallback.start()

    def feed(self, audio: np.ndarray) -> None:
        self.primary.feed(audio)
        self.fallback.feed(audio)

    def finish(self) -> Transcript:
        p = self.primary.finish()
        f = self.fallback.finish()  # always finished: the decoder must leave its utterance
        return self._choose(p, None if self._confident(p) else f)
