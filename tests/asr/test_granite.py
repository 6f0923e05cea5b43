"""Granite Speech backend on a tiny randomly initialised model of the same architecture."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from robostar_asr.exceptions import AudioFormatError, CheckpointError
from robostar_asr.recognizer import Transcript

pytest.importorskip("torch")
pytest.importorskip("transformers")

from robostar_asr.granite import (
    GraniteSpeechRecognizer,
    log_mel_features,
    num_audio_tokens,
)
from tests.asr.tiny_granite import build_tiny_granite


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_tiny_granite(tmp_path_factory.mktemp("granite"))


def _tone(seconds: float) -> np.ndarray:
    t = np.arange(round(seconds * 16000)) / 16000
    return (0.3 * np.sin(2 * np.pi * 440 * t)).astype(np.float32)


def test_log_mel_matches_an_independent_numpy_spectrogram() -> None:
    from transformers.audio_utils import mel_filter_bank, spectrogram, window_function

    x = _tone(0.5) + 0.01 * np.random.default_rng(0).standard_normal(8000).astype(np.float32)
    ours = log_mel_features(x).numpy()[0]  # (T//2, 160)
    fb = mel_filter_bank(
        num_frequency_bins=257,
        num_mel_filters=80,
        min_frequency=0.0,
        max_frequency=8000.0,
        sampling_rate=16000,
        norm=None,
        mel_scale="htk",
    )
    win = window_function(400, "hann", periodic=True, frame_length=512, center=True)
    mel = spectrogram(
        x.astype(np.float64),
        win,
        frame_length=512,
        hop_length=160,
        fft_length=512,
        power=2.0,
        center=True,
        pad_mode="reflect",
        mel_filters=fb,
    )
    logmel = np.log10(np.maximum(mel.T, 1e-10))  # (T, 80)
    logmel = np.maximum(logmel, logmel.max() - 8.0) / 4 + 1
    logmel = logmel[: logmel.shape[0] // 2 * 2].reshape(-1, 160)
    assert ours.shape == logmel.shape == (25, 160)  # 8000 // 160 + 1 = 51 frames -> 25 pairs
    assert np.allclose(ours, logmel, atol=2e-3)


def test_num_audio_tokens_follows_the_projector_windows() -> None:
    # 2 s: 201 mel frames -> 100 encoder frames -> 7 windows of 15 -> 7 * 3 queries
    assert num_audio_tokens(32000, hop_length=160, window_size=15, downsample_rate=5) == 21
    assert num_audio_tokens(160 * 29, hop_length=160, window_size=15, downsample_rate=5) == 3


def test_tiny_model_loads_and_transcribes(tiny_dir: Path) -> None:
    rec = GraniteSpeechRecognizer.from_pretrained(tiny_dir, max_new_tokens=5)
    feats, n = rec.features(_tone(1.0))
    assert tuple(feats.shape) == (1, 50, 160) and n == 12
    t = rec.transcribe(_tone(1.0))
    assert isinstance(t, Transcript)
    assert len(t.text.split()) <= 5  # random weights: some words, at most max_new_tokens
    assert t.timing.audio_s == 1.0 and t.timing.decode_s > 0
    assert rec.transcribe(np.zeros(0, np.float32)).text == ""
    with pytest.raises(AudioFormatError):
        rec.transcribe(np.zeros((10, 2), np.float32))


def test_deterministic_greedy_decoding(tiny_dir: Path) -> None:
    rec = GraniteSpeechRecognizer.from_pretrained(tiny_dir, max_new_tokens=4)
    assert rec.transcribe(_tone(0.7)).text == rec.transcribe(_tone(0.7)).text


def test_missing_or_incomplete_checkpoints_raise(tmp_path: Path, tiny_dir: Path) -> None:
    with pytest.raises(CheckpointError, match=r"config\.json"):
        GraniteSpeechRecognizer.from_pretrained(tmp_path / "nothing")
    with pytest.raises(CheckpointError, match=r"config\.json"):
        GraniteSpeechRecognizer.from_pretrained("")
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "config.json").write_text((tiny_dir / "config.json").read_text())
    with pytest.raises(CheckpointError, match="cannot load"):
        GraniteSpeechRecognizer.from_pretrained(broken)


REAL = os.environ.get("ROBOSTAR_GRANITE_CHECKPOINT", "")


NO_REAL = (
    "needs the real Granite Speech 4.1 weights: set ROBOSTAR_GRANITE_CHECKPOINT to a local "
    "checkpoint dir (no download here)"
)


@pytest.mark.skipif(not REAL, reason=NO_REAL)
def test_real_granite_checkpoint_transcribes_espeak_speech(tmp_path: Path) -> None:
    from robostar_asr.audio import load_audio
    from robostar_asr.tts import espeak_wav

    rec = GraniteSpeechRecognizer.from_pretrained(REAL)
    audio = load_audio(espeak_wav("please bring me a cup of coffee", tmp_path / "c.wav"))
    assert "coffee" in rec.transcribe(audio).text
