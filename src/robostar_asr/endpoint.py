"""Voice-activity endpointing: cut utterances out of a continuous 16 kHz audio stream.

Per analysis frame (``frame_s``, 20 ms) two features are computed:

- energy ``E`` [dBFS] = 10 log10(mean(x^2)) of the frame (full scale = 0 dB);
- speech-band ratio: the fraction of the (Hann-windowed) frame's spectral energy within
  ``speech_band_hz`` (100-4000 Hz). Voiced speech puts most of its energy there
  (fundamental and formants); white noise spreads it evenly (ratio ~ 0.49 at 16 kHz);
  mains hum sits below it.

A frame is *speech* if ``E > max(noise_floor + threshold_db, min_energy_db)`` and the band
ratio is at least ``min_band_ratio``. The noise floor follows the energy of non-speech
frames: down at once (a minimum tracker), up with time constant ``noise_rise_s`` (so
steady noise is learnt as background; during speech it rises ten times slower).

State machine (with hangover): SILENCE -> (``onset_s`` of consecutive speech frames) ->
SPEECH, the utterance starting ``pre_roll_s`` before the first speech frame -> (``hangover_s``
of non-speech) -> end. An utterance whose voiced time is below ``min_speech_s`` is
discarded (clicks, coughs); one reaching ``max_utterance_s`` is cut there (``forced``).

Events returned by ``Endpointer.process``: ``SpeechStarted`` (with the pre-roll audio),
``SpeechAudio`` (audio of an ongoing utterance, for streaming recognisers),
``SpeechEnded`` (the ``Utterance``) and ``SpeechDiscarded``. Memory is bounded by
``max_utterance_s`` of audio plus the pre-roll, whatever the stream's length.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from robostar_asr.audio import SAMPLE_RATE
from robostar_asr.exceptions import EndpointerConfigError
from robostar_asr.recognizer import check_audio

__all__ = [
    "Endpointer",
    "EndpointerConfig",
    "SpeechAudio",
    "SpeechDiscarded",
    "SpeechEnded",
    "SpeechEvent",
    "SpeechStarted",
    "Utterance",
    "frame_features",
    "segment",
]


@dataclass(frozen=True)
class EndpointerConfig:
    """Voice-activity endpointing parameters (durations in [s], levels in [dB])."""

    frame_s: float = 0.02  # analysis frame length [s]
    threshold_db: float = 10.0  # speech: energy above the noise floor by this much [dB]
    min_energy_db: float = -55.0  # frames quieter than this are never speech [dBFS]
    speech_band_hz: tuple[float, float] = (100.0, 4000.0)  # band of voiced speech [Hz]
    min_band_ratio: float = 0.6  # least fraction of frame energy in the speech band
    onset_s: float = 0.06  # consecutive speech needed to start an utterance [s]
    hangover_s: float = 0.3  # non-speech that ends an utterance [s] (no espeak-ng sentence split)
    min_speech_s: float = 0.2  # utterances with less voiced time are discarded [s]
    max_utterance_s: float = 15.0  # longer utterances are cut here [s]
    pre_roll_s: float = 0.2  # audio kept before the first speech frame [s]
    noise_rise_s: float = 2.0  # time constant of the noise floor rising [s]
    keep_audio: bool = True  # store each utterance's samples in ``Utterance.audio``

    def validate(self) -> None:
        """Raise ``EndpointerConfigError`` naming the first bad value."""
        positive = ("frame_s", "onset_s", "hangover_s", "max_utterance_s", "noise_rise_s")
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise EndpointerConfigError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("min_speech_s", "pre_roll_s", "threshold_db"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise EndpointerConfigError(f"{name} must be a finite number >= 0, got {v!r}")
        if not 0.0 <= self.min_band_ratio <= 1.0:
            raise EndpointerConfigError(
                f"min_band_ratio must be in [0, 1], got {self.min_band_ratio!r}"
            )
        lo, hi = self.speech_band_hz
        if not 0 <= lo < hi <= SAMPLE_RATE / 2:
            raise EndpointerConfigError(
                f"speech_band_hz must satisfy 0 <= lo < hi <= {SAMPLE_RATE / 2}, "
                f"got {self.speech_band_hz!r}"
            )
        if self.min_speech_s >= self.max_utterance_s:
            raise EndpointerConfigError(
                f"min_speech_s ({self.min_speech_s}) must be < max_utterance_s "
                f"({self.max_utterance_s})"
            )
        if round(self.frame_s * SAMPLE_RATE) < 64:
            raise EndpointerConfigError(f"frame_s {self.frame_s!r} is below 4 ms")


@dataclass(frozen=True)
class Utterance:
    """One endpointed utterance; sample indices count from the start of the stream."""

    start_sample: int  # first sample (pre-roll included)
    end_sample: int  # one past the last sample (hangover included)
    speech_end_sample: int  # one past the last speech frame
    voiced_s: float  # total duration of speech frames [s]
    forced: bool  # cut at max_utterance_s rather than ended by silence
    audio: np.ndarray | None  # (end - start,) float32, or None if keep_audio is False

    @property
    def start_s(self) -> float:
        return self.start_sample / SAMPLE_RATE

    @property
    def end_s(self) -> float:
        return self.end_sample / SAMPLE_RATE

    @property
    def speech_end_s(self) -> float:
        return self.speech_end_sample / SAMPLE_RATE

    @property
    def duration_s(self) -> float:
        return (self.end_sample - self.start_sample) / SAMPLE_RATE


@dataclass(frozen=True)
class SpeechStarted:
    start_sample: int
    audio: np.ndarray  # pre-roll + onset frames, float32


@dataclass(frozen=True)
class SpeechAudio:
    audio: np.ndarray  # more audio of the ongoing utterance, float32


@dataclass(frozen=True)
class SpeechEnded:
    utterance: Utterance


@dataclass(frozen=True)
class SpeechDiscarded:
    start_sample: int
    end_sample: int
    voiced_s: float  # below min_speech_s [s]


SpeechEvent = SpeechStarted | SpeechAudio | SpeechEnded | SpeechDiscarded


def frame_features(
    frames: np.ndarray, *, band_hz: tuple[float, float] = (100.0, 4000.0)
) -> tuple[np.ndarray, np.ndarray]:
    """Energy [dBFS] and speech-band energy ratio of (F, L) frames -> two (F,) arrays."""
    frames = np.asarray(frames, dtype=np.float64)
    energy_db = 10.0 * np.log10(np.mean(frames**2, axis=1) + 1e-12)
    L = frames.shape[1]
    spec = np.abs(np.fft.rfft(frames * np.hanning(L), axis=1)) ** 2  # (F, L//2+1)
    freqs = np.fft.rfftfreq(L, 1.0 / SAMPLE_RATE)
    band = (freqs >= band_hz[0]) & (freqs <= band_hz[1])
    total = spec[:, 1:].sum(axis=1) + 1e-20  # DC excluded
    ratio = spec[:, band].sum(axis=1) / total
    return energy_db, ratio


class Endpointer:
    """Streaming voice-activity endpointer over float32 mono 16 kHz audio."""

    def __init__(self, config: EndpointerConfig | None = None) -> None:
        self.config = config or EndpointerConfig()
        self.config.validate()
        c = self.config
        self.frame_len = round(c.frame_s * SAMPLE_RATE)
        fs = self.frame_len / SAMPLE_RATE
        self._onset_frames = max(1, round(c.onset_s / fs))
        self._hang_frames = max(1, round(c.hangover_s / fs))
        self._max_frames = max(1, int(c.max_utterance_s / fs))
        self._pre_frames = round(c.pre_roll_s / fs)
        self._rise = fs / c.noise_rise_s  # per-frame rise rate of the floor [fraction of gap]
        self.reset()

    def reset(self) -> None:
        """Forget the stream (noise floor, partial frames, ongoing utterance)."""
        self._pending = np.zeros(0, dtype=np.float32)  # < one frame of samples
        self._n_frames = 0  # frames consumed since the stream start
        self._floor_db: float | None = None
        self._history: deque[np.ndarray] = deque(maxlen=self._pre_frames + self._onset_frames)
        self._run = 0  # consecutive speech frames while silent
        self._in_speech = False
        self._utt: list[np.ndarray] = []  # frames of the ongoing utterance
        self._utt_start = 0  # frame index of its first frame
        self._utt_frames = 0
        self._voiced = 0
        self._silence = 0
        self._last_speech = 0  # frame index one past the last speech frame

    @property
    def in_speech(self) -> bool:
        return self._in_speech

    @property
    def noise_floor_db(self) -> float | None:
        """Current noise floor estimate [dBFS] (None before the first frame)."""
        return self._floor_db

    def buffered_samples(self) -> int:
        """Samples held in memory now (ongoing utterance, pre-roll, partial frame)."""
        n = self._pending.size + sum(f.size for f in self._history)
        return n + sum(f.size for f in self._utt)

    def process(self, audio: np.ndarray) -> list[SpeechEvent]:
        """Consume more (N,) float32 16 kHz audio; return the events it completes."""
        x = check_audio(audio)
        if self._pending.size:
            x = np.concatenate([self._pending, x])
        n = x.size // self.frame_len
        self._pending = x[n * self.frame_len :].copy()
        if n == 0:
            return []
        frames = x[: n * self.frame_len].reshape(n, self.frame_len)
        energy, ratio = frame_features(frames, band_hz=self.config.speech_band_hz)
        events: list[SpeechEvent] = []
        streamed: list[np.ndarray] = []  # SpeechAudio of this call, merged
        for i in range(n):
            self._step(frames[i], float(energy[i]), float(ratio[i]), events, streamed)
        if streamed:
            events.append(SpeechAudio(np.concatenate(streamed)))
        return events

    def flush(self) -> list[SpeechEvent]:
        """End of stream: end (or discard) the ongoing utterance; then ``reset``."""
        events: list[SpeechEvent] = []
        if self._in_speech:
            if self._pending.size:
                self._utt.append(self._pending)
            events.append(self._end(forced=False, extra=self._pending.size))
        self.reset()
        return events

    # --- internals ----------------------------------------------------------------------
    def _is_speech(self, energy_db: float, ratio: float) -> bool:
        c = self.config
        if self._floor_db is None:
            self._floor_db = energy_db
        speech = (
            energy_db > max(self._floor_db + c.threshold_db, c.min_energy_db)
            and ratio >= c.min_band_ratio
        )
        if energy_db < self._floor_db:
            self._floor_db = energy_db
        else:
            rise = self._rise * (0.1 if speech or self._in_speech else 1.0)
            self._floor_db += rise * (energy_db - self._floor_db)
        return speech

    def _step(self, frame, energy_db, ratio, events, streamed) -> None:
        speech = self._is_speech(energy_db, ratio)
        idx = self._n_frames
        self._n_frames += 1
        if not self._in_speech:
            self._history.append(frame)
            self._run = self._run + 1 if speech else 0
            if self._run >= self._onset_frames:
                frames = list(self._history)
                self._in_speech = True
                self._utt = frames
                self._utt_start = idx + 1 - len(frames)
                self._utt_frames = len(frames)
                self._voiced = self._run
                self._silence = 0
                self._last_speech = idx + 1
                self._history.clear()
                self._run = 0
                start = self._utt_start * self.frame_len
                events.append(SpeechStarted(start, np.concatenate(frames)))
            return
        self._utt.append(frame)
        self._utt_frames += 1
        streamed.append(frame)
        if speech:
            self._voiced += 1
            self._silence = 0
            self._last_speech = idx + 1
        else:
            self._silence += 1
        if self._silence >= self._hang_frames or self._utt_frames >= self._max_frames:
            if streamed:
                events.append(SpeechAudio(np.concatenate(streamed)))
                streamed.clear()
            events.append(self._end(forced=self._silence < self._hang_frames))

    def _end(self, *, forced: bool, extra: int = 0) -> SpeechEvent:
        c = self.config
        start = self._utt_start * self.frame_len
        end = start + self._utt_frames * self.frame_len + extra
        voiced_s = self._voiced * self.frame_len / SAMPLE_RATE
        frames, self._utt = self._utt, []
        self._in_speech = False
        self._run = 0
        if voiced_s < c.min_speech_s:
            return SpeechDiscarded(start, end, voiced_s)
        audio = np.concatenate(frames).astype(np.float32) if c.keep_audio else None
        utt = Utterance(start, end, self._last_speech * self.frame_len, voiced_s, forced, audio)
        return SpeechEnded(utt)


def segment(
    chunks: Iterable[np.ndarray] | np.ndarray, config: EndpointerConfig | None = None
) -> Iterator[Utterance]:
    """Utterances of a whole signal or of an iterable of chunks (float32 mono 16 kHz)."""
    ep = Endpointer(config)
    if isinstance(chunks, np.ndarray):
        chunks = [chunks]
    for chunk in chunks:
        for ev in ep.process(chunk):
            if isinstance(ev, SpeechEnded):
                yield ev.utterance
    for ev in ep.flush():
        if isinstance(ev, SpeechEnded):
            yield ev.utterance
