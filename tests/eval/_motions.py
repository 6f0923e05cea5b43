"""Small deterministic 133-D motion sets for the evaluation tests."""

from __future__ import annotations

import numpy as np

from robostar_core.motion import layout


def smooth_motion(rng: np.random.Generator, T: int, *, amplitude: float = 0.3) -> np.ndarray:
    """(T, 133) sum of a few random sinusoids per dimension [rad], float32."""
    t = np.arange(T)[:, None] / 24.0
    x = np.zeros((T, layout.DIM))
    for _ in range(3):
        freq = rng.uniform(0.2, 1.5, size=layout.DIM)
        phase = rng.uniform(0, 2 * np.pi, size=layout.DIM)
        x += (
            amplitude
            / 3
            * rng.uniform(0.2, 1.0, size=layout.DIM)
            * np.sin(2 * np.pi * freq * t + phase)
        )
    return x.astype(np.float32)


def motion_set(seed: int, n: int, lo: int = 30, hi: int = 70) -> list[np.ndarray]:
    """``n`` smooth motions with random lengths in [lo, hi); some end with a held pose."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        x = smooth_motion(rng, int(rng.integers(lo, hi)))
        if i % 4 == 0:  # a held final pose for a third of the sequence
            k = len(x) // 3
            x[-k:] = x[-k - 1]
        out.append(x)
    return out
