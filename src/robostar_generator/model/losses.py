"""Training objective of appendix A.3.

L = (1 / sum_m w_m) sum_m w_m sum_p alpha_p CE^(m,p) + 0.20 L_len + 0.03 L_con

with raw scale weights w = (1.25, 1.10, 1.00, 1.25) for divisors (8, 4, 2, 1) (sum 4.60)
and part weights alpha = (1.0, 0.625, 0.625). CE^(m,p) is the mean over valid (non-padding)
positions, without label smoothing. L_con is the symmetric InfoNCE (tau = 0.07) between
l2-normalised mean-pooled text states and motion embeddings (part token embeddings of the
ground-truth finest scale mixed 0.2 / 0.4 / 0.4 and mean-pooled over valid positions).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

PAPER_SCALE_WEIGHTS: tuple[float, ...] = (1.25, 1.10, 1.00, 1.25)


def default_scale_weights(num_scales: int) -> tuple[float, ...]:
    """Raw scale weights for M scales.

    M = 4 gives the paper's (1.25, 1.10, 1.00, 1.25). Generalisation for other M: the
    coarsest and the finest scale keep 1.25 (the coarse layout and the decoded scale
    matter most), the intermediate scales fall linearly from 1.10 to 1.00; M = 1 gives (1.0,)
    (the weight is normalised away), M = 2 gives (1.25, 1.25), M = 3 (1.25, 1.10, 1.25).
    """
    if num_scales == 1:
        return (1.0,)
    inner = num_scales - 2
    mids = [1.1] if inner == 1 else [1.1 - 0.1 * i / (inner - 1) for i in range(inner)]
    return (1.25, *[round(x, 10) for x in mids], 1.25)


def normalised_scale_weights(raw: tuple[float, ...]) -> torch.Tensor:
    """w_m / sum_m w_m, shape (M,)."""
    w = torch.tensor(raw, dtype=torch.float32)
    return w / w.sum()


def masked_token_ce(
    logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor
) -> torch.Tensor:
    """Mean CE over valid positions.

    Args:
        logits: (B, L, V); target: (B, L) long; valid: (B, L) bool.

    Returns:
        Scalar; 0 (with a graph) when nothing is valid.
    """
    ce = F.cross_entropy(logits.float().transpose(1, 2), target, reduction="none")  # (B, L)
    v = valid.to(ce.dtype)
    return (ce * v).sum() / v.sum().clamp_min(1.0)


def symmetric_info_nce(text: torch.Tensor, motion: torch.Tensor, tau: float) -> torch.Tensor:
    """Symmetric InfoNCE of (B, D) text and motion embeddings (l2-normalised here).

    s_ij = t_i . m_j / tau; loss = -(1/2B) sum_i [log softmax_j s_ij + log softmax_j s_ji].
    The other batch elements are the negatives; B = 1 gives 0.
    """
    t = F.normalize(text.float(), dim=-1)
    m = F.normalize(motion.float(), dim=-1)
    s = t @ m.T / tau  # (B, B)
    labels = torch.arange(s.shape[0], device=s.device)
    return 0.5 * (F.cross_entropy(s, labels) + F.cross_entropy(s.T, labels))


def total_loss(
    ce: list[dict[str, torch.Tensor]],
    *,
    scale_weights: tuple[float, ...],
    part_weights: dict[str, float],
    length_loss: torch.Tensor,
    contrastive_loss: torch.Tensor,
    length_weight: float = 0.20,
    contrastive_weight: float = 0.03,
) -> torch.Tensor:
    """Combine per-(scale, part) CE terms ``ce[m][part]`` into the appendix A.3 objective."""
    w = normalised_scale_weights(scale_weights)
    token = sum(
        w[m].item() * sum(part_weights[p] * ce_m[p] for p in ce_m) for m, ce_m in enumerate(ce)
    )
    return token + length_weight * length_loss + contrastive_weight * contrastive_loss
