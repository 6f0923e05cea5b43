"""Fixtures for the speech front end: a small template corpus, espeak-ng speech, an LM."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

from robostar_asr.adapted import AdaptedModel, AdaptedModelConfig, build_adapted_model
from robostar_asr.audio import load_audio
from robostar_asr.tts import espeak_available, espeak_wav

_SUBJECTS = ["i", "you", "we", "they", "my mother", "the teacher", "my brother", "the doctor"]
_THIRD = {"my mother", "the teacher", "my brother", "the doctor"}
_VERBS = ["want", "need", "like", "see", "buy", "bring", "find", "eat", "drink", "read"]
_OBJECTS = ["water", "coffee", "a book", "the car", "some bread", "the house", "an apple",
            "my keys", "the letter", "a ticket"]  # fmt: skip
_TIMES = ["today", "tomorrow", "every morning", "tonight", "on sunday", "next week"]


def template_sentence(rng: random.Random) -> str:
    """One sentence of a small everyday-English domain (subject verb object [time])."""
    s = rng.choice(_SUBJECTS)
    v = rng.choice(_VERBS)
    if s in _THIRD:
        v = v + "s"
    out = f"{s} {v} {rng.choice(_OBJECTS)}"
    if rng.random() < 0.5:
        out += " " + rng.choice(_TIMES)
    return out


@pytest.fixture(scope="session")
def corpus() -> tuple[list[str], list[str]]:
    """(train, test) template sentences; test sentences never occur in train."""
    rng = random.Random(0)
    train = list(dict.fromkeys(template_sentence(rng) for _ in range(1500)))[:600]
    seen = set(train)
    test = [s for s in dict.fromkeys(template_sentence(rng) for _ in range(2000)) if s not in seen]
    return train, test[:20]


@pytest.fixture(scope="session")
def adapted_model(tmp_path_factory: pytest.TempPathFactory, corpus) -> AdaptedModel:
    out = tmp_path_factory.mktemp("adapted")
    return build_adapted_model(corpus[0], out, config=AdaptedModelConfig())  # closed vocabulary


@pytest.fixture(scope="session")
def speech_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not espeak_available():
        pytest.skip("espeak-ng and sox are not installed (the setup step installs them)")
    return tmp_path_factory.mktemp("speech")


@pytest.fixture(scope="session")
def test_clips(speech_dir: Path, corpus) -> list[tuple[str, np.ndarray]]:
    """Six held-out test sentences spoken by espeak-ng: (text, float32 16 kHz audio)."""
    out = []
    for i, s in enumerate(corpus[1][:6]):
        out.append((s, load_audio(espeak_wav(s, speech_dir / f"t{i}.wav"))))
    return out


def low_noise(seconds: float, *, seed: int = 0, level: float = 1e-3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.standard_normal(round(seconds * 16000)) * level).astype(np.float32)
