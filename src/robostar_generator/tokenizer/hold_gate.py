"""The decoder's hold gate: still holds stay still (an extension; the paper has none).

SynthSign's signs rest and hold between movements with no motion at all, and the tokens of a
hold still change from one to the next (the encoder sees the movements around it), so a plain
convolutional decoder turns a hold into a small jitter: the Dynamic Degree of its
reconstruction of still holds is near 1 where the ground truth's is 0. The hold gate turns
that regression problem into a decision. Per part and output frame the decoder emits a
proposal ``p_t`` and a gate ``g_t`` in (0, 1), and the output follows

    y_0 = p_0,    y_t = g_t * y_{t-1} + (1 - g_t) * p_t,

so a closed gate (``g_t -> 1``) holds the previous pose exactly and an open one (``g_t -> 0``)
passes the proposal. The recurrence is causal: it adds no lookahead, and a streaming decoder
continues it across chunks from the last frame it emitted. It is affine per frame, so it gives
the same result on normalised and on raw (de-normalised) features.
"""

from __future__ import annotations

import torch

__all__ = ["apply_hold"]


def apply_hold(
    proposal: torch.Tensor, gate: torch.Tensor, previous: torch.Tensor | None = None
) -> torch.Tensor:
    """Run the hold recurrence over time.

    Args:
        proposal: (B, T, D) the decoder's proposals ``p_t``.
        gate: (B, T, 1) or (B, T, D) gates ``g_t`` in [0, 1].
        previous: (B, D) the output frame before ``t = 0`` (a stream's last emitted frame);
            ``None``: the sequence starts here and ``y_0 = p_0``.

    Returns:
        (B, T, D) outputs ``y_t`` (differentiable in ``proposal`` and ``gate``).
    """
    if proposal.ndim != 3 or gate.ndim != 3 or gate.shape[:2] != proposal.shape[:2]:
        raise ValueError(
            f"proposal (B, T, D) and gate (B, T, 1|D), got {proposal.shape}, {gate.shape}"
        )
    T = proposal.shape[1]
    out = []
    y = previous
    for t in range(T):
        p = proposal[:, t]
        y = p if y is None else gate[:, t] * y + (1.0 - gate[:, t]) * p
        out.append(y)
    if not out:
        return proposal
    return torch.stack(out, dim=1)
