"""Inputs of the back-translator: frozen part FSQ codes + per-chunk continuous statistics.

Both come from the frozen motion tokenizer: it normalises the raw motion, repeats each
sequence's last frame up to a multiple of its factor (4 frames per token) and yields one code
per part and chunk. For every 4-frame chunk the continuous statistics of the *normalised*
133-D motion are its mean, its endpoint displacement (last minus first frame) and its
(population) standard deviation: 3 x 133 = 399 features per token position.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from robostar_core.motion import layout
from robostar_eval.exceptions import InvalidInputError
from robostar_generator.tokenizer.model import MotionTokenizer

__all__ = ["STATS_DIM", "MotionFeatures", "chunk_statistics", "extract_features"]

STATS_DIM = 3 * layout.DIM


def chunk_statistics(x: torch.Tensor, factor: int) -> torch.Tensor:
    """(B, factor*L, 133) normalised motion -> (B, L, 399) [mean | end - start | std]."""
    B, W, D = x.shape
    if W % factor:
        raise InvalidInputError(f"frame count {W} is not a multiple of the factor {factor}")
    c = x.reshape(B, W // factor, factor, D)
    mean = c.mean(dim=2)
    disp = c[:, :, -1] - c[:, :, 0]
    std = c.std(dim=2, unbiased=False)
    return torch.cat([mean, disp, std], dim=-1)


@dataclass
class MotionFeatures:
    """Back-translator inputs of one sequence.

    Attributes:
        codes: {part: (L,) int64} finest FSQ code ids of the frozen tokenizer.
        stats: (L, 399) float32 chunk statistics.
    """

    codes: dict[str, np.ndarray]
    stats: np.ndarray

    @property
    def length(self) -> int:
        """Token length L."""
        return self.stats.shape[0]


@torch.no_grad()
def extract_features(
    tokenizer: MotionTokenizer, motions: Sequence[np.ndarray], *, batch_size: int = 64
) -> list[MotionFeatures]:
    """Codes and chunk statistics of raw motions (T_i, 133) [rad] with the frozen tokenizer."""
    if len(motions) == 0:
        raise InvalidInputError("no motions to extract features from")
    tokenizer.eval()
    out: list[MotionFeatures] = []
    for start in range(0, len(motions), batch_size):
        chunk = [np.asarray(m, dtype=np.float32) for m in motions[start : start + batch_size]]
        for k, m in enumerate(chunk):
            if m.ndim != 2 or m.shape[1] != layout.DIM or m.shape[0] == 0:
                raise InvalidInputError(
                    f"motion {start + k} must be (T>0, {layout.DIM}), got {m.shape}"
                )
        lengths = [len(m) for m in chunk]
        T = max(lengths)
        batch = np.zeros((len(chunk), T, layout.DIM), np.float32)
        for b, m in enumerate(chunk):
            batch[b, : len(m)] = m
        x, _, _, L = tokenizer.prepare(batch, lengths)
        codes, _ = tokenizer.encode(batch, lengths)
        stats = chunk_statistics(x, tokenizer.factor).cpu().numpy()
        for b in range(len(chunk)):
            n = int(L[b])
            out.append(
                MotionFeatures(
                    codes={p: codes[p][b, :n].cpu().numpy().astype(np.int64) for p in codes},
                    stats=stats[b, :n].astype(np.float32),
                )
            )
    return out
