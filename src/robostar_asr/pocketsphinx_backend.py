"""The embedded default recogniser: pocketsphinx (CMU Sphinx) with the wheel's en-us model.

``PocketsphinxRecognizer.generic()`` decodes with the wheel's generic en-us trigram LM;
``PocketsphinxRecognizer.adapted(model)`` with the project's domain-adapted LM and
dictionary (``adapted.AdaptedModel``, built from a domain text on first use and cached). The
adapted LM keeps the generic vocabulary's most probable words at unigram level, so open speech
is still transcribed (see ``lm``).

The recogniser is streaming: ``start`` / ``feed`` / ``finish`` run pocketsphinx's first
pass while audio arrives; ``finish`` runs the remaining pass (bestpath). It is
not thread-safe: one utterance at a time per instance.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from robostar_asr.adapted import AdaptedModel
from robostar_asr.audio import SAMPLE_RATE, float_to_int16
from robostar_asr.exceptions import CheckpointError, RecognizerError
from robostar_asr.recognizer import Timing, Transcript, WordSegment, check_audio

__all__ = ["DECODER_DEFAULTS", "PocketsphinxRecognizer"]

# Decoder settings for every LM (generic and adapted alike, so WER comparisons stay LM
# comparisons). Measured on 60 SynthSign VAL sentences (espeak-ng; scripts/bench_asr.py
# tunes nothing, the README has the table):
# * topn 16 (wheel default 4): Gaussians scored per frame and codebook of the phonetically
#   tied mixture model; exacter acoustic scores, adapted WER 0.37 -> 0.30 whole-utterance,
#   at about 1.6x the first-pass CPU (RTF 0.12 -> 0.20).
# * fwdflat off: the flat-lexicon second pass re-searches the whole utterance after it ends;
#   it cost 0.15 s mean / 0.30 s max of end-of-speech latency with topn 16, and without it
#   the WER is the same within noise (0.30 -> 0.29 whole, 0.28 -> 0.31 streamed with the
#   open-vocabulary LM, 0.26 / 0.28 closed). The bestpath (lattice) pass stays.
DECODER_DEFAULTS: dict[str, Any] = {"topn": 16, "fwdflat": False}

_FRAME_RATE = 100.0  # pocketsphinx feature frames per second [1/s]
_TINY = 1e-300  # floor of an acoustic density before its log
_FILLERS = {"<s>", "</s>", "<sil>", "[NOISE]", "<unk>"}


class PocketsphinxRecognizer:
    """pocketsphinx decoder over 16 kHz mono audio.

    Args:
        lm_path: ARPA or binary n-gram LM; None = the wheel's generic ``en-us.lm.bin``.
        dict_path: pronunciation dictionary; None = the wheel's ``cmudict-en-us.dict``.
        hmm_path: acoustic model directory; None = the wheel's en-us model. A directory
            written by ``acoustic.adapt_acoustic_model`` (MAP, or MLLR with its
            ``mllr_matrix``) adapts the recogniser to one speaker.
        options: further pocketsphinx config values (e.g. ``{"beam": 1e-60}``), applied over
            :data:`DECODER_DEFAULTS`.
    """

    def __init__(
        self,
        *,
        lm_path: str | Path | None = None,
        dict_path: str | Path | None = None,
        hmm_path: str | Path | None = None,
        options: dict[str, Any] | None = None,
    ) -> None:
        import pocketsphinx as ps

        kwargs: dict[str, Any] = {"samprate": SAMPLE_RATE, "loglevel": "FATAL"}
        for key, path in (("lm", lm_path), ("dict", dict_path), ("hmm", hmm_path)):
            if path is not None:
                if not Path(path).exists():
                    raise CheckpointError(f"pocketsphinx {key} file {str(path)!r} does not exist")
                kwargs[key] = str(path)
        if hmm_path is not None and (Path(hmm_path) / "mllr_matrix").is_file():
            kwargs["mllr"] = str(Path(hmm_path) / "mllr_matrix")  # acoustic.adapt_acoustic_model
        kwargs.update(DECODER_DEFAULTS)
        kwargs.update(options or {})
        try:
            self._decoder = ps.Decoder(**kwargs)
        except (RuntimeError, ValueError, KeyError) as exc:
            raise RecognizerError(f"pocketsphinx could not load {kwargs}: {exc}") from None
        self.lm_path = Path(self._decoder.config["lm"])
        self._active = False
        self._n_samples = 0
        self._decode_s = 0.0

    @classmethod
    def generic(cls, **kwargs: Any) -> PocketsphinxRecognizer:
        """The wheel's generic en-us LM and CMUdict."""
        return cls(**kwargs)

    @classmethod
    def adapted(cls, model: AdaptedModel, **kwargs: Any) -> PocketsphinxRecognizer:
        """A domain-adapted LM (``adapted.default_adapted_model(domain)`` builds and caches
        one from a domain text)."""
        return cls(lm_path=model.lm_path, dict_path=model.dict_path, **kwargs)

    # --- streaming ----------------------------------------------------------------------
    def start(self) -> None:
        """Begin an utterance (an unfinished one is discarded)."""
        if self._active:
            self._decoder.end_utt()
        self._decoder.start_utt()
        self._active = True
        self._n_samples = 0
        self._decode_s = 0.0

    def feed(self, audio: np.ndarray) -> None:
        """Decode more (N,) float32 16 kHz audio of the current utterance (first pass)."""
        if not self._active:
            raise RecognizerError("feed() called before start()")
        x = check_audio(audio)
        if x.size == 0:
            return
        t0 = time.perf_counter()
        self._decoder.process_raw(float_to_int16(x).tobytes(), no_search=False, full_utt=False)
        self._decode_s += time.perf_counter() - t0
        self._n_samples += x.size

    def finish(self) -> Transcript:
        """End the utterance: run the final passes and return the transcript."""
        if not self._active:
            raise RecognizerError("finish() called before start()")
        t0 = time.perf_counter()
        self._decoder.end_utt()
        self._active = False
        hyp = self._decoder.hyp()
        words: list[WordSegment] = []
        log_ascore = 0.0
        if hyp is not None:
            for seg in self._decoder.seg():
                # the binding gives the density itself; a very long segment can underflow
                log_ascore += math.log(max(seg.ascore, _TINY))
                if seg.word in _FILLERS or seg.word.startswith("["):
                    continue
                word = seg.word.split("(")[0]  # pronunciation variants: word(2)
                words.append(
                    WordSegment(
                        word,
                        seg.start_frame / _FRAME_RATE,
                        (seg.end_frame + 1) / _FRAME_RATE,
                        float(np.clip(seg.prob, 0.0, 1.0)),
                    )
                )
        finish_s = time.perf_counter() - t0
        self._decode_s += finish_s
        text = " ".join(w.word for w in words)
        conf = float(np.mean([w.confidence for w in words])) if words else None
        timing = Timing(self._n_samples / SAMPLE_RATE, self._decode_s, finish_s)
        n_frames = self._n_samples / SAMPLE_RATE * _FRAME_RATE
        acoustic = log_ascore / n_frames if hyp is not None and n_frames >= 1 else None
        return Transcript(text, conf, timing, tuple(words), acoustic_score=acoustic)

    # --- whole utterance ----------------------------------------------------------------
    def transcribe(self, audio: np.ndarray) -> Transcript:
        """Transcribe one utterance of (N,) float32 mono 16 kHz audio.

        Unlike streaming, the whole utterance is known, so cepstral mean normalisation uses
        the utterance's own mean (``full_utt``), which is more accurate on a first utterance.
        """
        x = check_audio(audio)
        self.start()
        if x.size:
            t0 = time.perf_counter()
            self._decoder.process_raw(float_to_int16(x).tobytes(), full_utt=True)
            self._decode_s += time.perf_counter() - t0
            self._n_samples = x.size
        return self.finish()
