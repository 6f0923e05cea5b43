"""A tiny deterministic corpus and tiny model pieces for the baseline tests."""

from __future__ import annotations

import numpy as np
import torch

from robostar_baselines import Corpus
from robostar_core.motion import Motion
from robostar_generator.model import BackboneConfig

WORDS = ("hello", "thank", "you", "good", "morning", "friend")


def word_clip(word: str, rng: np.random.Generator, n: int = 12) -> np.ndarray:
    """n frames of the word's own sinusoid pattern plus a little noise [rad]."""
    k = WORDS.index(word) + 1
    t = np.arange(n)[:, None]
    dims = np.arange(133)[None]
    return 0.5 * np.sin(0.3 * k * t + 0.1 * k * dims) + rng.normal(0, 0.01, (n, 133))


def toy_motions(n: int, seed: int = 0) -> list[Motion]:
    """Sentences of 1-3 words; each word contributes 12 frames."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        words = [WORDS[j] for j in rng.integers(0, len(WORDS), size=rng.integers(1, 4))]
        data = np.concatenate([word_clip(w, rng) for w in words]).astype(np.float32)
        out.append(Motion(data, 24.0, text=" ".join(words), name=f"toy{i}"))
    return out


def toy_corpus(n_train: int = 16, n_test: int = 3) -> Corpus:
    rng = np.random.default_rng(7)
    dictionary = {
        w: [Motion(word_clip(w, rng).astype(np.float32), 24.0, text=w)] for w in WORDS[:4]
    }
    return Corpus(toy_motions(n_train, 0), toy_motions(n_test, 1), dictionary, "toy")


def tiny_backbone() -> BackboneConfig:
    return BackboneConfig(
        kind="scratch", scratch_width=32, scratch_layers=1, scratch_heads=2, max_length=512
    )


def tiny_tokenizer(quantizer: str = "fsq", seed: int = 0):
    from robostar_generator.tokenizer import MotionTokenizer, TokenizerConfig

    torch.manual_seed(seed)
    return MotionTokenizer(
        TokenizerConfig(width=16, latent_dim=16, depth=1, quantizer=quantizer)
    ).eval()
