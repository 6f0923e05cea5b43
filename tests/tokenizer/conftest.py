from __future__ import annotations

import numpy as np
import pytest
import torch

from robostar_generator.tokenizer.config import TokenizerConfig
from robostar_generator.tokenizer.model import MotionTokenizer, fit_normalizer


def procedural_motions(n: int, *, seed: int = 0, t_min: int = 9, t_max: int = 40) -> list:
    """Smooth random (T, 133) sequences with motion-like low-rank structure.

    Two slow sinusoids per sample (random frequency and phase) mixed into 133 dims by one fixed
    matrix, plus small noise: learnable by a 3-D-per-4-frames bottleneck, unlike white noise.
    """
    mix = np.random.default_rng(12345).normal(0, 0.3, (2, 133))
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        T = int(rng.integers(t_min, t_max + 1))
        t = np.arange(T)[:, None] / 24.0
        freq = rng.uniform(0.2, 1.0, (1, 2))
        phase = rng.uniform(0, 2 * np.pi, (1, 2))
        z = np.sin(2 * np.pi * freq * t + phase)  # (T, 2)
        x = z @ mix + rng.normal(0, 0.01, (T, 133))
        out.append(x.astype(np.float32))
    return out


def pad_batch(arrays: list) -> tuple[np.ndarray, np.ndarray]:
    T = max(a.shape[0] for a in arrays)
    out = np.zeros((len(arrays), T, 133), dtype=np.float32)
    for i, a in enumerate(arrays):
        out[i, : a.shape[0]] = a
    return out, np.array([a.shape[0] for a in arrays])


TINY = {"width": 16, "latent_dim": 16, "depth": 2, "dilation_growth": 2}


@pytest.fixture
def tiny_tokenizer() -> MotionTokenizer:
    torch.manual_seed(0)
    motions = procedural_motions(8, seed=1)
    return MotionTokenizer(TokenizerConfig(**TINY), fit_normalizer(motions)).eval()


@pytest.fixture(autouse=True)
def _one_thread() -> object:
    """Tiny models run fastest single-threaded on a shared 2-core machine."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
