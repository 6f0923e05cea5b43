"""Stream transcription: one result per spoken utterance, none for noise; the CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import soundfile as sf

from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer
from robostar_asr.stream import StreamTranscriber, measure_latency
from tests.asr.conftest import low_noise

ROOT = Path(__file__).resolve().parents[2]


def _stream(clips) -> np.ndarray:
    parts = [low_noise(0.8)]
    for _, a in clips:
        parts += [a, low_noise(1.0, seed=len(parts))]
    return np.concatenate(parts)


def test_one_result_per_utterance_and_none_for_noise(adapted_model, test_clips) -> None:
    rec = PocketsphinxRecognizer.adapted(adapted_model)
    starts, drops = [], []
    st = StreamTranscriber(rec, on_speech_start=starts.append, on_drop=drops.append)
    x = _stream(test_clips[:3])
    results = []
    for i in range(0, x.size, 1600):
        results += st.process(x[i : i + 1600])
    results += st.flush()
    assert len(results) == 3 == len(starts)
    assert all(r.text for r in results)
    assert all(r.endpoint_to_text_s < 0.5 for r in results)
    assert [r.utterance.start_s for r in results] == sorted(starts)
    noise = (np.random.default_rng(3).standard_normal(16000 * 3) * 0.2).astype(np.float32)
    assert st.process(noise) + st.flush() == []


def test_measure_latency_reports_every_utterance(adapted_model, test_clips) -> None:
    rec = PocketsphinxRecognizer.adapted(adapted_model)
    out = measure_latency(rec, [a for _, a in test_clips[:2]], realtime=False)
    assert out["n_utterances"] == 2
    assert out["endpoint_to_text_s_max"] < 0.5


def test_transcribe_cli(adapted_model, test_clips, tmp_path: Path) -> None:
    wav = tmp_path / "two.wav"
    sf.write(str(wav), _stream(test_clips[:2]), 16000)
    lm, dic = str(adapted_model.lm_path), str(adapted_model.dict_path)
    cmd = [
        sys.executable,
        str(ROOT / "scripts" / "transcribe.py"),
        str(wav),
        "--lm",
        lm,
        "--dict",
        dic,
        "--json",
    ]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    assert len(out.strip().splitlines()) == 2
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"RIFF1234WAVEjunkjunk")
    proc = subprocess.run([*cmd[:2], str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2 and "cannot decode" in proc.stderr
