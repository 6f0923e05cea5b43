"""The recogniser interface: float32 mono 16 kHz audio in, a ``Transcript`` out.

Two protocols:

- ``Recognizer.transcribe(audio) -> Transcript`` for a whole utterance;
- ``StreamingRecognizer`` (``start`` / ``feed`` / ``finish``) for audio that arrives while
  the speaker talks, so that only the tail of the work is left when the end of the
  utterance is detected (the ASR node uses it for its latency). ``BufferedStream`` turns
  any ``Recognizer`` into one by buffering.

Backends: ``PocketsphinxRecognizer`` (embedded default, ``pocketsphinx_backend``) and
``GraniteSpeechRecognizer`` (``granite``; torch and transformers imported lazily).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from robostar_asr.audio import SAMPLE_RATE
from robostar_asr.exceptions import AudioFormatError, RecognizerError

__all__ = [
    "BufferedStream",
    "Recognizer",
    "StreamingRecognizer",
    "Timing",
    "Transcript",
    "WordSegment",
    "check_audio",
]


@dataclass(frozen=True)
class Timing:
    """Where the time went for one utterance."""

    audio_s: float  # duration of the audio [s]
    decode_s: float  # wall-clock time spent in the recogniser, all calls together [s]
    finish_s: float = 0.0  # wall-clock time of the last call (end of audio -> text) [s]

    @property
    def rtf(self) -> float:
        """Real-time factor: decode time / audio duration (0 for empty audio)."""
        return self.decode_s / self.audio_s if self.audio_s > 0 else 0.0


@dataclass(frozen=True)
class WordSegment:
    """One recognised word with its time span within the utterance."""

    word: str
    start_s: float  # [s] from the start of the utterance audio
    end_s: float  # [s]
    confidence: float | None = None  # posterior probability in [0, 1], if the backend has one


@dataclass(frozen=True)
class Transcript:
    """The recognised text of one utterance (normalised: lower case, no punctuation)."""

    text: str
    confidence: float | None  # in [0, 1]; None if the backend gives none
    timing: Timing
    words: tuple[WordSegment, ...] = field(default=())
    source: str = ""  # which model produced it, where a recogniser combines several
    # log of the backend's acoustic score (density) of the best path per 10 ms frame, if
    # it has one (pocketsphinx; ``choice`` compares it between language models)
    acoustic_score: float | None = None
    explanation: str = ""  # why this transcript, where a recogniser chose among several


def check_audio(audio: np.ndarray) -> np.ndarray:
    """Validate recogniser input: (N,) float finite samples -> float32 clipped to [-1, 1].

    Raises ``AudioFormatError`` for another shape, an integer dtype or NaN/inf.
    """
    x = np.asarray(audio)
    if x.ndim != 1:
        raise AudioFormatError(
            f"recognisers take mono (N,) audio at {SAMPLE_RATE} Hz, got shape {x.shape}; "
            "use audio.as_float_mono first"
        )
    if not np.issubdtype(x.dtype, np.floating):
        raise AudioFormatError(
            f"recognisers take float audio in [-1, 1], got dtype {x.dtype}; "
            "use audio.int16_to_float first"
        )
    if not np.all(np.isfinite(x)):
        raise AudioFormatError("audio contains non-finite samples (NaN or inf)")
    return np.clip(x.astype(np.float32, copy=False), -1.0, 1.0)


@runtime_checkable
class Recognizer(Protocol):
    """Whole-utterance speech recognition."""

    def transcribe(self, audio: np.ndarray) -> Transcript:
        """Transcribe (N,) float32 mono audio at 16 kHz; empty audio gives empty text."""
        ...


@runtime_checkable
class StreamingRecognizer(Protocol):
    """Incremental recognition of one utterance at a time."""

    def start(self) -> None:
        """Begin a new utterance (discarding any unfinished one)."""
        ...

    def feed(self, audio: np.ndarray) -> None:
        """Add (N,) float32 mono 16 kHz audio to the current utterance."""
        ...

    def finish(self) -> Transcript:
        """End the current utterance and return its transcript."""
        ...


class BufferedStream:
    """``StreamingRecognizer`` over any ``Recognizer``: buffers, transcribes in ``finish``.

    Memory grows with the utterance; callers bound utterances (``Endpointer`` does).
    """

    def __init__(self, recognizer: Recognizer) -> None:
        self.recognizer = recognizer
        self._chunks: list[np.ndarray] | None = None

    def start(self) -> None:
        self._chunks = []

    def feed(self, audio: np.ndarray) -> None:
        if self._chunks is None:
            raise RecognizerError("feed() called before start()")
        self._chunks.append(check_audio(audio))

    def finish(self) -> Transcript:
        if self._chunks is None:
            raise RecognizerError("finish() called before start()")
        audio = np.concatenate(self._chunks) if self._chunks else np.zeros(0, np.float32)
        self._chunks = None
        return self.recognizer.transcribe(audio)
