"""Speaker adaptation of the acoustic model: Sphinx files, sendump, MAP / MLLR end to end."""

from __future__ import annotations

import json
import random
import shutil
import struct

import jiwer
import numpy as np
import pytest

from robostar_asr import acoustic
from robostar_asr.acoustic import (
    AdaptationError,
    adapt_acoustic_model,
    missing_tools,
    read_s3_array,
    read_sendump,
    wheel_acoustic_model,
    write_s3_array,
)
from robostar_asr.exceptions import BackendUnavailableError, CheckpointError
from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer
from robostar_asr.text import normalize
from robostar_asr.tts import espeak_wav
from tests.asr.conftest import template_sentence

needs_tools = pytest.mark.skipif(
    bool(missing_tools()), reason=f"adaptation tools missing: {missing_tools()}"
)


def test_s3_arrays_round_trip_and_a_flipped_byte_is_caught(tmp_path) -> None:
    a = np.random.default_rng(0).random((7, 3, 5))
    path = write_s3_array(tmp_path / "w", a)
    np.testing.assert_allclose(read_s3_array(path), a.astype(np.float32))
    raw = bytearray(path.read_bytes())
    raw[-10] ^= 0xFF  # inside the data
    (tmp_path / "bad").write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match="checksum"):
        read_s3_array(tmp_path / "bad")
    (tmp_path / "short").write_bytes(bytes(raw[:-40]))
    with pytest.raises(CheckpointError, match="truncated"):
        read_s3_array(tmp_path / "short")
    (tmp_path / "text").write_text("not a parameter file")
    with pytest.raises(CheckpointError, match="not a Sphinx"):
        read_s3_array(tmp_path / "text")


def test_checksum_matches_the_one_sphinxbase_wrote_into_the_wheel_model() -> None:
    raw = (wheel_acoustic_model() / "means").read_bytes()
    start = raw.index(b"endhdr\n") + len(b"endhdr\n") + 4  # after the byte-order mark
    words = np.frombuffer(raw[start:-4], "<u4")
    assert acoustic._checksum(words) == struct.unpack("<I", raw[-4:])[0]


def test_sendump_expands_to_the_weights_pocketsphinx_decodes_with(tmp_path, test_clips) -> None:
    w = read_sendump(wheel_acoustic_model() / "sendump")
    assert w.shape == (5126, 3, 128) and np.all((w > 0) & (w <= 1))
    # quantised weights: every senone's mixture sums to 1 within the quantisation
    assert np.all(np.abs(w.sum(-1) - 1) < 0.1)
    # the same model with the expanded weights instead of the sendump decodes the same text
    hmm = tmp_path / "hmm"
    shutil.copytree(wheel_acoustic_model(), hmm)
    (hmm / "sendump").unlink()
    write_s3_array(hmm / "mixture_weights", w)
    _, audio = test_clips[0]
    assert (
        PocketsphinxRecognizer(hmm_path=hmm).transcribe(audio).text
        == PocketsphinxRecognizer().transcribe(audio).text
    )
    (tmp_path / "junk").write_bytes(b"\x05\x00\x00\x00abcd\x00" + b"\x00" * 8)
    with pytest.raises(CheckpointError, match="sendump"):
        read_sendump(tmp_path / "junk")


def test_unusable_input_is_a_named_error(tmp_path, monkeypatch) -> None:
    wav = tmp_path / "a.wav"  # input is checked before the tools and before any audio
    with pytest.raises(AdaptationError, match=r"no pronunciation.*zzyzzx"):
        adapt_acoustic_model([(wav, "hello zzyzzx")], tmp_path / "out")
    with pytest.raises(AdaptationError, match="no transcribed speech"):
        adapt_acoustic_model([(wav, "  ")], tmp_path / "out")
    with pytest.raises(AdaptationError, match="method"):
        adapt_acoustic_model([(wav, "hello")], tmp_path / "out", method="vtln")
    assert not (tmp_path / "out").exists()  # nothing half-written
    monkeypatch.setattr(acoustic, "SPHINXTRAIN", tmp_path / "nowhere")
    monkeypatch.setattr(acoustic.shutil, "which", lambda name: None)
    with pytest.raises(BackendUnavailableError, match=r"apt-get install .*sphinxtrain"):
        adapt_acoustic_model([(wav, "hello")], tmp_path / "out")


@needs_tools
@pytest.mark.slow
@pytest.mark.parametrize("method", ["map", "mllr"])
def test_adapting_to_espeak_lowers_the_wer_on_held_out_sentences(
    method, adapted_model, corpus, test_clips, speech_dir, tmp_path
) -> None:
    """Adaptation speech: template TRAIN sentences (the test clips are held out)."""
    from robostar.adapt_asr import main as adapt_main

    rng = random.Random(1)
    train = [s for s in dict.fromkeys(template_sentence(rng) for _ in range(200))
             if s in set(corpus[0])][:40]  # fmt: skip
    tsv = tmp_path / "voice.tsv"
    lines = []
    for i, s in enumerate(train):
        wav = espeak_wav(s, tmp_path / f"a{i}.wav", words_per_minute=130 if i % 2 else 160)
        lines.append(f"{wav.name}\t{s}")  # relative to the TSV, as a user would write it
    tsv.write_text("\n".join(lines) + "\n")
    out = tmp_path / "am"
    assert adapt_main(["--recordings", str(tsv), "--out", str(out), "--method", method]) == 0
    info = json.loads((out / "adaptation.json").read_text())
    assert (info["method"], info["utterances"]) == (method, len(train)) and len(train) >= 20
    assert (out / "mllr_matrix").is_file() == (method == "mllr")

    refs = [normalize(t) for t, _ in test_clips]

    def wer(hmm) -> float:
        rec = PocketsphinxRecognizer.adapted(adapted_model, hmm_path=hmm)
        return jiwer.wer(refs, [rec.transcribe(a).text or "<empty>" for _, a in test_clips])

    before, after = wer(None), wer(out)
    assert after < before, (before, after)
