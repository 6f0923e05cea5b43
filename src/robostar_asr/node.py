"""robostar_asr node: speech (topic, file or microphone) -> /robostar/text (+ /robostar/events).

Thin ROS shell over ``stream.StreamTranscriber`` (endpointing + streaming recognition).
Each utterance's text is published on /robostar/text (std_msgs/String) as soon as its end
is detected; the timing goes to the log and to a robostar_msgs/PipelineEvent (stage "asr")
on /robostar/events: STARTED at speech onset, FINISHED with the text, DROPPED for
utterances too short or without words, FAILED on recogniser errors. Bad audio chunks
(rate 0, channels 0, a sample count not a multiple of channels...) are logged and dropped.

QoS (``robostar_core.topics``): /robostar/audio RELIABLE KEEP_LAST 50, /robostar/text
RELIABLE KEEP_LAST 10, /robostar/events RELIABLE KEEP_LAST 50; all VOLATILE.

Run::

    .venv/bin/python -m robostar_asr.node --ros-args -p source:=file -p file:=speech.wav

Parameters (declared with descriptions, read-only: read once at start, so `ros2 param set`
is refused):
    source (str): "topic" (/robostar/audio), "file" or "mic".
    file (str): audio file for source=file.
    realtime (bool): pace source=file in real time (else as fast as decoding allows).
    chunk_s (float): chunk length read from a file or microphone [s].
    backend (str): "pocketsphinx" or "granite".
    lm (str): pocketsphinx LM: "auto" (default: every utterance decoded with both the adapted
        and the generic LM, the transcript a calibrated model expects to be better is kept,
        ``robostar_asr.choice``), "adapted" (built from ``domain``, cached), "generic",
        "mixed", or an ARPA path. "adapted" / "generic" force one model.
    dict (str): pronunciation dictionary for an ARPA path given in ``lm``.
    domain (str): domain text file for lm=auto / adapted / mixed (``robostar_asr.domain``; the
        launcher passes SynthSign's, written by ``robostar.domain``).
    generic_lm (str), lm_weight (float): lm=mixed interpolates the domain LM (weight
        ``lm_weight``) with this generic ARPA LM (``robostar_asr.mix``), open vocabulary.
    choice_model (str): for lm=auto, a ``ChoiceModel`` JSON ("" = the one fitted for the
        acoustic model: ``<hmm>/choice_model.json`` where it has one, else the shipped one).
    hmm (str): pocketsphinx acoustic model directory ("" = the wheel's en-us), e.g. one
        adapted to the speaker (``robostar adapt-asr``).
    restore_punctuation (bool): publish "Where is the library?" rather than the recogniser's
        "where is the library" (casing, *I*, the domain's names, final punctuation;
        ``robostar_asr.punctuate``); the words are never changed.
    checkpoint (str): Granite Speech checkpoint directory (backend=granite).
    device (str): torch device for Granite ("cpu", "cuda").
    hangover_s, min_speech_s, max_utterance_s, threshold_db (float): endpointer settings.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable

import numpy as np
from rclpy.node import Node
from robostar_msgs.msg import AudioChunk, PipelineEvent
from std_msgs.msg import String

from robostar_asr.backends import BACKENDS, build_recognizer
from robostar_asr.domain import DomainText
from robostar_asr.endpoint import Endpointer, EndpointerConfig
from robostar_asr.exceptions import AsrError, BadChunkError
from robostar_asr.punctuate import restore
from robostar_asr.sources import ChunkDecoder, FileSource, MicrophoneSource
from robostar_asr.stream import StreamResult, StreamTranscriber
from robostar_core import topics as T
from robostar_core.events import EventState
from robostar_core.interfaces import event_msg
from robostar_core.params import Param, declare_parameters
from robostar_core.rosmain import run_node

__all__ = ["AsrNode", "main"]

SOURCES = ("topic", "file", "mic")


class AsrNode(Node):
    """Endpoint and transcribe an audio stream; publish one String per utterance."""

    def __init__(self) -> None:
        super().__init__("robostar_asr")

        # every parameter configures the recogniser or the endpointer, built once at start:
        # read-only, so a runtime `ros2 param set` is refused instead of silently ignored
        cfg = EndpointerConfig()
        params = {
            "source": Param("topic", "topic | file | mic", choices=tuple(SOURCES)),
            "file": Param("", "audio file for source=file"),
            "realtime": Param(True, "pace a file in real time"),
            "chunk_s": Param(0.1, "file/mic chunk length [s]", positive=True),
            "backend": Param("pocketsphinx", "pocketsphinx | granite", choices=tuple(BACKENDS)),
            "lm": Param("auto", "auto | adapted | generic | mixed | ARPA path"),
            "dict": Param("", "dictionary for an ARPA lm path"),
            "domain": Param("", "domain text file for lm=auto / adapted / mixed"),
            "generic_lm": Param("", "generic ARPA LM interpolated in for lm=mixed"),
            "lm_weight": Param(0.5, "weight of the domain LM for lm=mixed", min=0.01, max=0.99),
            "choice_model": Param("", "lm=auto: chooser JSON ('' = the acoustic model's)"),
            "hmm": Param("", "acoustic model dir ('' = the wheel's en-us)"),
            "restore_punctuation": Param(
                True, "publish the transcript with casing and final punctuation restored"
            ),
            "checkpoint": Param("", "Granite Speech checkpoint dir"),
            "device": Param("cpu", "torch device for Granite"),
            "hangover_s": Param(cfg.hangover_s, "end silence [s]", positive=True),
            "min_speech_s": Param(cfg.min_speech_s, "min voiced [s]", min=0.0),
            "max_utterance_s": Param(
                cfg.max_utterance_s, "cut longer utterances [s]", positive=True
            ),
            "threshold_db": Param(cfg.threshold_db, "speech above noise floor [dB]"),
        }
        p = declare_parameters(self, params)
        self.source = p["source"]
        self._restore = bool(p["restore_punctuation"])
        self._names = DomainText.load(p["domain"]).names if p["domain"] else ()

        t0 = time.perf_counter()
        recognizer = build_recognizer(
            p["backend"],
            lm=p["lm"],
            dict_path=p["dict"],
            domain=p["domain"],
            generic_lm=p["generic_lm"],
            lm_weight=float(p["lm_weight"]),
            checkpoint=p["checkpoint"],
            device=p["device"],
            choice_model=p["choice_model"],
            hmm=p["hmm"],
        )
        self.get_logger().info(
            f"{p['backend']} recogniser ready in {time.perf_counter() - t0:.2f} s "
            f"(lm={p['lm']}, hmm={p['hmm'] or 'en-us'}, source={self.source})"
        )
        ep_cfg = EndpointerConfig(
            hangover_s=float(p["hangover_s"]),
            min_speech_s=float(p["min_speech_s"]),
            max_utterance_s=float(p["max_utterance_s"]),
            threshold_db=float(p["threshold_db"]),
            keep_audio=False,
        )
        self._lock = threading.Lock()  # the transcriber is fed from one thread at a time
        self.transcriber = StreamTranscriber(
            recognizer, Endpointer(ep_cfg), on_speech_start=self._on_start, on_drop=self._on_drop
        )
        self.decoder = ChunkDecoder()
        self.n_bad_chunks = 0
        self.n_published = 0

        self._pub_text = self.create_publisher(String, T.TEXT, T.qos_profile(T.TEXT))
        self._pub_events = self.create_publisher(PipelineEvent, T.EVENTS, T.qos_profile(T.EVENTS))
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if self.source == "topic":
            self.create_subscription(AudioChunk, T.AUDIO, self._on_chunk, T.qos_profile(T.AUDIO))
        else:
            if self.source == "file":
                chunks: Iterable[np.ndarray] = FileSource(
                    p["file"], chunk_s=float(p["chunk_s"]), realtime=bool(p["realtime"])
                )
            else:
                chunks = MicrophoneSource(chunk_s=float(p["chunk_s"]))
            self._thread = threading.Thread(target=self._run_source, args=(chunks,), daemon=True)
            self._thread.start()

    # --- audio in -----------------------------------------------------------------------
    def _on_chunk(self, msg: AudioChunk) -> None:
        try:
            audio = self.decoder.decode(msg.sample_rate, msg.channels, msg.samples)
        except BadChunkError as exc:
            self.n_bad_chunks += 1
            self.get_logger().warn(
                f"dropped bad audio chunk from {msg.header.frame_id[:60]!r}: {exc}"
            )
            return
        self._process(audio)

    def _run_source(self, chunks: Iterable[np.ndarray]) -> None:
        try:
            if isinstance(chunks, MicrophoneSource):
                with chunks:
                    self._consume(chunks)
            else:
                self._consume(chunks)
                self._publish_all(self.transcriber.flush())
                self.get_logger().info(f"end of {self.source}: {self.n_published} utterances")
        except AsrError as exc:
            self.get_logger().error(f"audio source failed: {exc}")
            self._event(EventState.FAILED, "", f"source: {exc}")

    def _consume(self, chunks: Iterable[np.ndarray]) -> None:
        for audio in chunks:
            if self._stop.is_set():
                return
            self._process(audio)

    def _process(self, audio: np.ndarray) -> None:
        with self._lock:
            try:
                results = self.transcriber.process(audio)
            except AsrError as exc:
                self.get_logger().error(f"recognition failed: {exc}")
                self._event(EventState.FAILED, "", str(exc))
                return
        self._publish_all(results)

    # --- out ----------------------------------------------------------------------------
    def _publish_all(self, results: list[StreamResult]) -> None:
        for r in results:
            text = restore(r.text, names=self._names) if self._restore else r.text
            self._pub_text.publish(String(data=text))
            self.n_published += 1
            t, u = r.transcript.timing, r.utterance
            conf = "n/a" if r.transcript.confidence is None else f"{r.transcript.confidence:.2f}"
            detail = (
                f"start_s={u.start_s:.3f} speech_end_s={u.speech_end_s:.3f} "
                f"end_s={u.end_s:.3f} audio_s={t.audio_s:.2f} decode_s={t.decode_s:.3f} "
                f"rtf={t.rtf:.3f} endpoint_to_text_s={r.endpoint_to_text_s:.3f} conf={conf}"
            )
            if r.transcript.source:
                detail += f" model={r.transcript.source}"
            if r.transcript.explanation:
                detail += f" {r.transcript.explanation}"
            self.get_logger().info(f"text {text!r} ({detail})")
            self._event(EventState.FINISHED, text, detail)

    def _on_start(self, start_s: float) -> None:
        self._event(EventState.STARTED, "", f"speech onset at {start_s:.3f} s")

    def _on_drop(self, reason: str) -> None:
        self.get_logger().info(f"utterance dropped: {reason}")
        self._event(EventState.DROPPED, "", reason)

    def _event(self, state: EventState, text: str, detail: str) -> None:
        now = self.get_clock().now().to_msg()
        self._pub_events.publish(event_msg("asr", state, text=text, detail=detail, stamp=now))

    def destroy_node(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(AsrNode, args)


if __name__ == "__main__":
    main()
