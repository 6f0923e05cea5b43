"""Finest-scale length predictor (appendix A.3): a max_tokens-way classifier.

Class k stands for length L_M = k + 1. Trained with label smoothing epsilon = 0.02
(target (1 - eps) one_hot(L - 1) + eps / K); at inference the argmax class is used, and a
user-supplied length overrides it.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from robostar_generator.model.exceptions import LengthRangeError


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of (B, S, H) over the valid positions of a (B, S) bool mask -> (B, H)."""
    m = mask.to(x.dtype)[..., None]
    return (x * m).sum(1) / m.sum(1).clamp_min(1.0)


class LengthPredictor(nn.Module):
    """MLP on the mean-pooled text encoding -> logits over lengths 1..max_tokens."""

    def __init__(self, text_dim: int, hidden: int, max_tokens: int = 100) -> None:
        super().__init__()
        self.max_tokens = max_tokens
        self.net = nn.Sequential(
            nn.Linear(text_dim, hidden), nn.GELU(), nn.Linear(hidden, max_tokens)
        )

    def forward(self, text_pooled: torch.Tensor) -> torch.Tensor:
        """(B, H) pooled text -> (B, max_tokens) length logits."""
        return self.net(text_pooled)

    def loss(
        self, logits: torch.Tensor, lengths: torch.Tensor, *, smoothing: float
    ) -> torch.Tensor:
        """Label-smoothed CE of (B, K) logits against lengths (B,) in [1, K]."""
        check_lengths(lengths, self.max_tokens)
        return F.cross_entropy(logits.float(), lengths - 1, label_smoothing=smoothing)

    @torch.no_grad()
    def predict(self, logits: torch.Tensor) -> torch.Tensor:
        """Argmax length (B,) in [1, max_tokens]."""
        return logits.argmax(-1) + 1


def check_lengths(lengths: torch.Tensor, max_tokens: int) -> None:
    """Raise :class:`LengthRangeError` unless every length is in [1, max_tokens]."""
    if lengths.numel() and (int(lengths.min()) < 1 or int(lengths.max()) > max_tokens):
        raise LengthRangeError(
            f"finest-scale lengths must be in [1, {max_tokens}], got {lengths.tolist()}"
        )
