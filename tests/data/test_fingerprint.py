"""Corpus fingerprints change with the content the code produces, and only with it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from robostar_core.motion import Motion
from robostar_data.fingerprint import how2sign_fingerprint, motions_fingerprint
from robostar_data.synth import SynthSign
from robostar_data.synth import render as render_module


@pytest.fixture(scope="module")
def fp0() -> str:
    return SynthSign(0).fingerprint()


def test_same_corpus_same_fingerprint(fp0: str) -> None:
    assert fp0.startswith("synthsign0-") and len(fp0) == len("synthsign0-") + 16
    assert SynthSign(0).fingerprint() == fp0


def test_other_seed_changes_it(fp0: str) -> None:
    assert SynthSign(1).fingerprint() != fp0


def test_a_changed_sign_changes_it(fp0: str) -> None:
    corpus = SynthSign(0)
    word = corpus.lexicon[10]
    other = corpus.signs[corpus.lexicon[11]]
    corpus.signs[word] = dataclasses.replace(other, word=word)
    assert corpus.fingerprint() != fp0


def test_a_changed_renderer_changes_it(fp0: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A renderer edit that keeps every sentence and sign still shows up (rendered sample)."""
    original = render_module.min_jerk
    monkeypatch.setattr(render_module, "min_jerk", lambda u: original(u) ** 1.5)
    assert SynthSign(0).fingerprint() != fp0


def test_motions_fingerprint_sees_frames_not_float_noise() -> None:
    rng = np.random.default_rng(0)
    clips = [Motion(rng.normal(size=(40, 133)).astype(np.float32), fps=24.0, text="a", name="x")]
    fp = motions_fingerprint({"train": clips})
    noisy = [Motion(clips[0].data + 1e-6, fps=24.0, text="a", name="x")]
    assert motions_fingerprint({"train": noisy}) == fp  # below the 1e-3 rad rounding step
    moved = clips[0].data.copy()
    moved[16, 5] += 0.01  # a sampled frame (every 16th)
    assert motions_fingerprint({"train": [Motion(moved, fps=24.0, text="a", name="x")]}) != fp
    renamed = [Motion(clips[0].data, fps=24.0, text="b", name="x")]
    assert motions_fingerprint({"train": renamed}) != fp


def test_how2sign_fingerprint_tracks_files(tmp_path: Path) -> None:
    poses = tmp_path / "train" / "poses" / "S1"
    poses.mkdir(parents=True)
    (poses / "S1_0_3D.pkl").write_bytes(b"12345")
    csv = tmp_path / "train" / "re_aligned"
    csv.mkdir(parents=True)
    (csv / "how2sign_realigned_train_preprocessed_fps.csv").write_text("SENTENCE_NAME\nS1\n")
    fp = how2sign_fingerprint(tmp_path)
    assert fp.startswith("how2sign-") and how2sign_fingerprint(tmp_path) == fp
    (poses / "S1_1_3D.pkl").write_bytes(b"1")
    assert how2sign_fingerprint(tmp_path) != fp
