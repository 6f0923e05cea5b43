"""pocketsphinx recogniser: the adapted LM beats the generic one on held-out espeak-ng speech."""

from __future__ import annotations

import math

import jiwer
import numpy as np
import pytest

from robostar_asr.exceptions import AudioFormatError, CheckpointError, RecognizerError
from robostar_asr.pocketsphinx_backend import DECODER_DEFAULTS, PocketsphinxRecognizer
from robostar_asr.recognizer import (
    BufferedStream,
    Recognizer,
    StreamingRecognizer,
    Transcript,
)
from robostar_asr.text import normalize
from tests.asr.conftest import low_noise


@pytest.fixture(scope="module")
def generic() -> PocketsphinxRecognizer:
    return PocketsphinxRecognizer.generic()


@pytest.fixture(scope="module")
def adapted(adapted_model) -> PocketsphinxRecognizer:
    return PocketsphinxRecognizer.adapted(adapted_model)


def _wer(rec, clips) -> float:
    refs = [normalize(t) for t, _ in clips]
    hyps = [rec.transcribe(a).text or "<empty>" for _, a in clips]
    return jiwer.wer(refs, hyps)


def test_adapted_lm_improves_wer_on_held_out_espeak_speech(generic, adapted, test_clips) -> None:
    clips = test_clips[:4]  # the generic LM is slow: keep the set small
    w_generic, w_adapted = _wer(generic, clips), _wer(adapted, clips)
    assert w_adapted <= w_generic / 2, (w_adapted, w_generic)
    assert w_adapted < 0.35


def test_transcript_fields(adapted, test_clips) -> None:
    _, audio = test_clips[0]
    t = adapted.transcribe(audio)
    assert isinstance(t, Transcript) and t.text
    assert t.confidence is not None and 0.0 <= t.confidence <= 1.0
    assert np.isclose(t.timing.audio_s, audio.size / 16000)
    assert 0 < t.timing.rtf < 2.0
    assert [w.word for w in t.words] == t.text.split()
    assert all(0 <= w.start_s < w.end_s <= t.timing.audio_s + 0.02 for w in t.words)
    # the best path's log acoustic density per 10 ms frame (the chooser compares it)
    assert t.acoustic_score is not None and math.isfinite(t.acoustic_score)
    assert adapted.transcribe(np.zeros(0, np.float32)).acoustic_score is None


def test_streaming_matches_the_protocols_and_transcribes(adapted, test_clips) -> None:
    assert isinstance(adapted, Recognizer) and isinstance(adapted, StreamingRecognizer)
    wer_stream = []
    for text, audio in test_clips[:3]:
        adapted.start()
        for i in range(0, audio.size, 1600):
            adapted.feed(audio[i : i + 1600])
        t = adapted.finish()
        wer_stream.append(jiwer.wer(normalize(text), t.text or "<empty>"))
        assert t.timing.finish_s < t.timing.decode_s
    assert np.mean(wer_stream) < 0.5


def test_silence_noise_and_empty_input(adapted) -> None:
    assert adapted.transcribe(np.zeros(0, np.float32)).text == ""
    assert adapted.transcribe(np.zeros(16000, np.float32)).text == ""
    t = adapted.transcribe(low_noise(1.0))
    assert isinstance(t.text, str)  # defined: some text or none, never an error


def test_bad_input_and_misuse(adapted, adapted_model, tmp_path) -> None:
    with pytest.raises(AudioFormatError, match="float"):
        adapted.transcribe(np.zeros(100, np.int16))
    with pytest.raises(AudioFormatError, match="mono"):
        adapted.transcribe(np.zeros((100, 2), np.float32))
    with pytest.raises(AudioFormatError, match="non-finite"):
        adapted.transcribe(np.array([np.nan], np.float32))
    fresh = PocketsphinxRecognizer.adapted(adapted_model)
    with pytest.raises(RecognizerError, match="before start"):
        fresh.feed(np.zeros(10, np.float32))
    with pytest.raises(CheckpointError, match="does not exist"):
        PocketsphinxRecognizer(lm_path=tmp_path / "missing.arpa")


def test_buffered_stream_wraps_a_plain_recognizer(adapted, test_clips) -> None:
    class WholeOnly:  # a Recognizer without streaming
        def transcribe(self, audio):
            return adapted.transcribe(audio)

    _, audio = test_clips[1]
    s = BufferedStream(WholeOnly())
    with pytest.raises(RecognizerError):
        s.feed(audio)
    s.start()
    for i in range(0, audio.size, 999):
        s.feed(audio[i : i + 999])
    assert s.finish().text == adapted.transcribe(audio).text


def test_test_speech_is_the_same_on_every_run(tmp_path) -> None:
    """espeak-ng + sox give identical samples for the same text (sox dithers repeatably)."""
    from robostar_asr.tts import espeak_available, espeak_wav

    if not espeak_available():
        pytest.skip("espeak-ng/sox not installed")
    a = espeak_wav("why is the father cool", tmp_path / "a.wav")
    b = espeak_wav("why is the father cool", tmp_path / "b.wav")
    assert a.read_bytes() == b.read_bytes()


def test_decoder_defaults_apply_to_every_lm_and_options_override_them(adapted_model) -> None:
    generic = PocketsphinxRecognizer.generic()
    domain = PocketsphinxRecognizer.adapted(adapted_model)
    for rec in (generic, domain):
        assert rec._decoder.config["topn"] == DECODER_DEFAULTS["topn"] == 16
        assert rec._decoder.config["fwdflat"] is False
    wheel = PocketsphinxRecognizer.generic(options={"topn": 4, "fwdflat": True})
    assert wheel._decoder.config["topn"] == 4 and wheel._decoder.config["fwdflat"] is True
