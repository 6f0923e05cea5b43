"""Stream transcription: endpointer events driving a streaming recogniser.

This is the functional core of the ASR node: audio chunks in, one ``StreamResult`` per
utterance out, as soon as the endpointer detects the utterance's end. While an utterance
is ongoing its audio is fed to the recogniser, so at the end only the recogniser's final
passes remain (``Transcript.timing.finish_s``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robostar_asr.audio import SAMPLE_RATE
from robostar_asr.endpoint import (
    Endpointer,
    EndpointerConfig,
    SpeechAudio,
    SpeechDiscarded,
    SpeechEnded,
    SpeechStarted,
    Utterance,
)
from robostar_asr.recognizer import (
    BufferedStream,
    Recognizer,
    StreamingRecognizer,
    Transcript,
)

__all__ = ["StreamResult", "StreamTranscriber", "measure_latency"]


@dataclass(frozen=True)
class StreamResult:
    """One transcribed utterance of the stream."""

    utterance: Utterance
    transcript: Transcript
    endpoint_to_text_s: float  # wall time from the end being detected to text ready [s]

    @property
    def text(self) -> str:
        return self.transcript.text


class StreamTranscriber:
    """Endpointing + streaming recognition over a continuous 16 kHz mono stream.

    Args:
        recognizer: a ``StreamingRecognizer`` (fed while the speaker talks) or a plain
            ``Recognizer`` (wrapped in ``BufferedStream``: transcribed at the end).
        endpointer: the VAD (default config if None).
        drop_empty: do not report utterances whose transcript is empty (noise).
        on_speech_start: called with the utterance's start time in the stream [s].
        on_drop: called with a reason when an utterance is not reported (too short,
            empty transcript).
    """

    def __init__(
        self,
        recognizer: StreamingRecognizer | Recognizer,
        endpointer: Endpointer | None = None,
        *,
        drop_empty: bool = True,
        on_speech_start: Callable[[float], None] | None = None,
        on_drop: Callable[[str], None] | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        if isinstance(recognizer, StreamingRecognizer):
            self.recognizer: StreamingRecognizer = recognizer
        else:
            self.recognizer = BufferedStream(recognizer)
        self.endpointer = endpointer or Endpointer(EndpointerConfig(keep_audio=False))
        self.drop_empty = drop_empty
        self._clock = clock
        self._on_start = on_speech_start
        self._on_drop = on_drop
        self.n_discarded = 0
        self.n_empty = 0

    def process(self, audio: np.ndarray) -> list[StreamResult]:
        """Consume (N,) float32 mono 16 kHz audio; return the utterances it completed."""
        return self._handle(self.endpointer.process(audio))

    def flush(self) -> list[StreamResult]:
        """End of stream: finish the ongoing utterance (if long enough)."""
        return self._handle(self.endpointer.flush())

    def _handle(self, events: Iterable) -> list[StreamResult]:
        out: list[StreamResult] = []
        for ev in events:
            if isinstance(ev, SpeechStarted):
                self.recognizer.start()
                self.recognizer.feed(ev.audio)
                if self._on_start is not None:
                    self._on_start(ev.start_sample / SAMPLE_RATE)
            elif isinstance(ev, SpeechAudio):
                self.recognizer.feed(ev.audio)
            elif isinstance(ev, SpeechDiscarded):
                self.n_discarded += 1
                self.recognizer.start()  # drop what was fed; the next start() resets again
                if self._on_drop is not None:
                    self._on_drop(f"too short: {ev.voiced_s:.2f} s of speech")
            elif isinstance(ev, SpeechEnded):
                t0 = self._clock()
                transcript = self.recognizer.finish()
                dt = self._clock() - t0
                if not transcript.text and self.drop_empty:
                    self.n_empty += 1
                    if self._on_drop is not None:
                        self._on_drop(f"no words in {ev.utterance.duration_s:.2f} s of audio")
                    continue
                out.append(StreamResult(ev.utterance, transcript, dt))
        return out


def measure_latency(
    recognizer: StreamingRecognizer | Recognizer,
    clips: list[np.ndarray],
    *,
    chunk_s: float = 0.1,
    gap_s: float = 1.5,
    realtime: bool = True,
    work: Path | None = None,
) -> dict:
    """Stream ``clips`` separated by ``gap_s`` of low noise in ``chunk_s`` chunks, paced in
    real time, and report per utterance: endpoint -> text and speech end -> text [s].

    "Speech end -> text" is the wall time from the arrival of the chunk holding the last
    speech frame to text ready: it includes the endpointer's hangover.
    """
    del work
    rng = np.random.default_rng(0)
    gap = (rng.standard_normal(round(gap_s * SAMPLE_RATE)) * 1e-3).astype(np.float32)
    stream = np.concatenate([gap, *[np.concatenate([c, gap]) for c in clips]])
    st = StreamTranscriber(recognizer)
    n = round(chunk_s * SAMPLE_RATE)
    arrival: list[float] = []  # wall time of each chunk's arrival
    rows = []
    t_start = time.perf_counter()
    for k, i in enumerate(range(0, stream.size, n)):
        if realtime:
            delay = t_start + (i + n) / SAMPLE_RATE - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        arrival.append(time.perf_counter())
        for r in st.process(stream[i : i + n]):
            t_text = time.perf_counter()
            chunk_of_end = min((r.utterance.speech_end_sample - 1) // n, k)
            rows.append(
                {
                    "text": r.text,
                    "endpoint_to_text_s": round(r.endpoint_to_text_s, 4),
                    "speech_end_to_text_s": round(t_text - arrival[chunk_of_end], 4),
                }
            )
    for r in st.flush():
        rows.append({"text": r.text, "endpoint_to_text_s": round(r.endpoint_to_text_s, 4)})
    e2t = [r["endpoint_to_text_s"] for r in rows]
    s2t = [r["speech_end_to_text_s"] for r in rows if "speech_end_to_text_s" in r]
    return {
        "n_clips": len(clips),
        "n_utterances": len(rows),
        "chunk_s": chunk_s,
        "hangover_s": st.endpointer.config.hangover_s,
        "endpoint_to_text_s_max": round(max(e2t), 4) if e2t else None,
        "speech_end_to_text_s_mean": round(float(np.mean(s2t)), 4) if s2t else None,
        "speech_end_to_text_s_max": round(max(s2t), 4) if s2t else None,
        "utterances": rows,
    }
