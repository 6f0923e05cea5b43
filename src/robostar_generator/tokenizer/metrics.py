"""Tokenizer quality measures: normalised reconstruction error and codebook statistics.

- Normalised MAE / RMSE (paper Table 4): over every valid frame and all 133 dimensions of the
  normalised features (``(x - mean) / (std + eps)`` with the tokenizer's own statistics).
- Codebook utilisation: fraction of the K_p ids used at least once; perplexity:
  ``exp(H)`` of the empirical id distribution (K_p when uniform, 1 when a single id is used).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from robostar_core.motion import layout

from .model import MotionTokenizer

__all__ = ["codebook_stats", "evaluate_reconstruction", "reconstruct"]


def codebook_stats(ids: np.ndarray | torch.Tensor, codebook_size: int) -> dict[str, float]:
    """Utilisation (fraction of ids used) and perplexity of a flat array of valid ids."""
    ids = torch.as_tensor(ids).reshape(-1).long()
    if ids.numel() == 0:
        return {"utilisation": 0.0, "perplexity": 0.0, "used": 0}
    counts = torch.bincount(ids, minlength=codebook_size).double()
    p = counts / counts.sum()
    nz = p[p > 0]
    return {
        "utilisation": float((counts > 0).double().mean()),
        "perplexity": float(torch.exp(-(nz * nz.log()).sum())),
        "used": int((counts > 0).sum()),
    }


@torch.no_grad()
def reconstruct(
    tokenizer: MotionTokenizer, motions: Sequence[np.ndarray], *, batch_size: int = 32
) -> tuple[list[np.ndarray], list[dict[str, np.ndarray]]]:
    """Encode and decode each (T_i, 133) raw motion; returns raw reconstructions (T_i, 133)
    cropped to the input length and the finest tokens ``{part: (ceil(T_i / 4),)}``."""
    tokenizer.eval()
    recons: list[np.ndarray] = []
    tokens: list[dict[str, np.ndarray]] = []
    for s in range(0, len(motions), batch_size):
        chunk = motions[s : s + batch_size]
        T = max(m.shape[0] for m in chunk)
        data = np.zeros((len(chunk), T, layout.DIM), dtype=np.float32)
        for i, m in enumerate(chunk):
            data[i, : m.shape[0]] = m
        lengths = [m.shape[0] for m in chunk]
        ids, L = tokenizer.encode(data, lengths)
        out = tokenizer.decode(ids, L).cpu().numpy()
        for i, m in enumerate(chunk):
            recons.append(out[i, : m.shape[0]])
            tokens.append({p: t[i, : int(L[i])].cpu().numpy() for p, t in ids.items()})
    return recons, tokens


def evaluate_reconstruction(
    tokenizer: MotionTokenizer, motions: Sequence[np.ndarray], *, batch_size: int = 32
) -> dict[str, float]:
    """Normalised MAE/RMSE (all dims and per part) and per-part codebook statistics."""
    recons, tokens = reconstruct(tokenizer, motions, batch_size=batch_size)
    nz = tokenizer.normalizer
    err = np.concatenate([nz.apply(r) - nz.apply(m) for r, m in zip(recons, motions, strict=True)])
    out: dict[str, float] = {
        "norm_mae": float(np.abs(err).mean()),
        "norm_rmse": float(np.sqrt((err**2).mean())),
        "frames": int(err.shape[0]),
    }
    for p, ix in layout.PART_INDICES.items():
        out[f"norm_mae_{p}"] = float(np.abs(err[:, ix]).mean())
        out[f"norm_rmse_{p}"] = float(np.sqrt((err[:, ix] ** 2).mean()))
        ids = np.concatenate([t[p] for t in tokens])
        stats = codebook_stats(ids, tokenizer.vocab_sizes[p])
        out[f"utilisation_{p}"] = stats["utilisation"]
        out[f"perplexity_{p}"] = stats["perplexity"]
    return out
