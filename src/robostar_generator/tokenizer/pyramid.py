"""The multi-scale token pyramid (paper sec. 3.1, appendix A.1).

Every coarser scale is built *directly* from the finest-scale tokens of each part (neither
recursive nor residual):

1. dequantize the finest ids ``z^(M,p)`` of a sample's valid length ``L`` to code vectors ``q_i``;
2. for divisor ``d_m`` the scale length is ``L_m = max(1, ceil(L / d_m))``;
3. output position ``r = 0..L_m-1`` averages ``q_i`` over ``[a_r, b_r)`` with
   ``a_r = floor(r L / L_m)``, ``b_r = ceil((r + 1) L / L_m)`` (adjacent intervals may overlap by
   one position when ``L_m`` does not divide ``L``; no tail is dropped, no zero is padded);
4. each pooled vector is projected onto its nearest valid code (squared L2 over the part's
   implicit codebook); ``d_m = 1`` copies the finest ids without pooling or re-quantization.

Pooling runs in the quantizer's code space (FSQ: the (K, d_q) grid in [-1, 1]); the three parts
share the scale lengths. Batched sequences of different lengths are pooled over each sample's own
valid length and padded to the batch maximum at every scale with ``pad_id`` (see ``masks``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import torch

from robostar_core.pyramid import DEFAULT_DIVISORS, check_divisors, scale_lengths

from .exceptions import EmptyBatchError, ShapeError

__all__ = [
    "DEFAULT_DIVISORS",
    "Quantizer",
    "TokenPyramid",
    "build_pyramid",
    "pool_intervals",
    "pooling_matrix",
    "scale_lengths",
]


class Quantizer(Protocol):
    """What the pyramid needs from a part quantizer (FSQ or the VQ codebook)."""

    codebook_size: int

    def indices_to_codes(self, indices: torch.Tensor) -> torch.Tensor: ...

    def nearest_indices(self, vectors: torch.Tensor) -> torch.Tensor: ...


def pool_intervals(L: int, L_m: int) -> list[tuple[int, int]]:
    """Appendix A.1 pooling intervals ``[a_r, b_r)`` for ``r = 0..L_m-1`` (integer arithmetic)."""
    if L < 1 or not 1 <= L_m <= L:
        raise ShapeError(f"need 1 <= L_m <= L, got L={L}, L_m={L_m}")
    return [((r * L) // L_m, -(-((r + 1) * L) // L_m)) for r in range(L_m)]


def pooling_matrix(L: int, L_m: int) -> torch.Tensor:
    """Row-stochastic (L_m, L) matrix ``W`` with ``W[r, a_r:b_r] = 1 / (b_r - a_r)``."""
    W = torch.zeros(L_m, L)
    for r, (a, b) in enumerate(pool_intervals(L, L_m)):
        W[r, a:b] = 1.0 / (b - a)
    return W


@dataclass
class TokenPyramid:
    """Multi-scale part tokens of a batch, coarsest scale first.

    Attributes:
        scales: per scale ``{part: LongTensor (B, max_b L_m[b])}``; padding holds ``pad_id``.
        lengths: per scale the valid lengths, LongTensor (B,).
        masks: per scale BoolTensor (B, max_b L_m[b]), True on valid positions.
        divisors: the temporal divisors, coarsest first (last is 1 = finest).
    """

    scales: list[dict[str, torch.Tensor]]
    lengths: list[torch.Tensor]
    masks: list[torch.Tensor]
    divisors: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.scales)

    def sample(self, b: int) -> list[dict[str, torch.Tensor]]:
        """Sample ``b``'s unpadded tokens: per scale ``{part: (L_m,)}``."""
        return [
            {p: t[b, : int(n[b])] for p, t in s.items()}
            for s, n in zip(self.scales, self.lengths, strict=True)
        ]


def build_pyramid(
    tokens: Mapping[str, torch.Tensor],
    lengths: torch.Tensor | Sequence[int],
    quantizers: Mapping[str, Quantizer],
    divisors: Sequence[int] = DEFAULT_DIVISORS,
    *,
    pad_id: int = 0,
) -> TokenPyramid:
    """Build the token pyramid from finest-scale tokens.

    Args:
        tokens: ``{part: LongTensor (B, L_M)}`` finest ids in ``[0, K_p)`` (positions past a
            sample's length are ignored).
        lengths: valid finest lengths per sample, (B,), each in ``[1, L_M]``.
        quantizers: ``{part: quantizer}`` providing ``indices_to_codes`` / ``nearest_indices``.
        divisors: temporal divisors, strictly decreasing, ending in 1.
        pad_id: value written at padded positions.

    Raises:
        ShapeError: parts disagree in shape, or a quantizer is missing.
        EmptyBatchError: a length is < 1 (or the batch is empty).
        TokenIndexError: a valid id lies outside its part's vocabulary.
    """
    divs = check_divisors(divisors)
    parts = list(tokens)
    missing = [p for p in parts if p not in quantizers]
    if not parts or missing:
        raise ShapeError(f"need tokens for >= 1 part and a quantizer for each; missing {missing}")
    B, L_max = tokens[parts[0]].shape
    for p in parts:
        if tokens[p].ndim != 2 or tuple(tokens[p].shape) != (B, L_max):
            raise ShapeError(
                f"part {p!r} tokens have shape {tuple(tokens[p].shape)}, expected {(B, L_max)}"
            )
    lens = torch.as_tensor(lengths, dtype=torch.long).reshape(-1)
    if B == 0:
        raise EmptyBatchError("empty batch (B = 0)")
    if lens.shape[0] != B:
        raise ShapeError(f"lengths has {lens.shape[0]} entries for a batch of {B}")
    if (lens < 1).any() or (lens > L_max).any():
        bad = lens[(lens < 1) | (lens > L_max)][0].item()
        raise EmptyBatchError(f"token length {bad} outside [1, {L_max}]")

    device = tokens[parts[0]].device
    per_len = [scale_lengths(int(n), divs) for n in lens.tolist()]  # (B, M)
    scales: list[dict[str, torch.Tensor]] = []
    out_lengths: list[torch.Tensor] = []
    masks: list[torch.Tensor] = []
    for m, d in enumerate(divs):
        Lm = torch.tensor([pl[m] for pl in per_len], dtype=torch.long, device=device)
        width = int(Lm.max())
        mask = torch.arange(width, device=device)[None, :] < Lm[:, None]
        scale: dict[str, torch.Tensor] = {}
        for p in parts:
            ids = tokens[p].long()
            out = torch.full((B, width), pad_id, dtype=torch.long, device=ids.device)
            for b in range(B):
                n, lm = int(lens[b]), int(Lm[b])
                valid = ids[b, :n]
                if d == 1:
                    quantizers[p].indices_to_codes(valid)  # validates the vocabulary
                    out[b, :n] = valid
                    continue
                codes = quantizers[p].indices_to_codes(valid).float()  # (n, d_q)
                pooled = pooling_matrix(n, lm).to(codes.device) @ codes  # (lm, d_q)
                out[b, :lm] = quantizers[p].nearest_indices(pooled)
            scale[p] = out
        scales.append(scale)
        out_lengths.append(Lm)
        masks.append(mask)
    return TokenPyramid(scales=scales, lengths=out_lengths, masks=masks, divisors=divs)
