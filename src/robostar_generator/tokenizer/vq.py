"""Vector quantizer with an EMA codebook: the VQ-VAE variant of the paper's Table 4 ablation.

Same interface as :class:`~robostar_generator.tokenizer.fsq.FSQ` (``codebook_size``,
``codebook``, ``quantize``, ``commitment_loss``, ``indices_to_codes``, ``nearest_indices``), so
the part tokenizer and the pyramid use either. With codebook sizes 96 (body) and 192 (hands)
and the same 4x temporal compression it matches the FSQ tokenizer's bits per second.

- ``quantize(z)``: nearest codebook row (squared L2), straight-through gradients.
- ``commitment_loss``: the VQ-VAE term ``mean ||z - sg(e)||^2`` over valid positions and
  dimensions (the codebook itself is not trained by gradients).
- :meth:`ema_update` (called by the tokenizer in training mode): exponential moving averages
  of assignment counts and sums, ``decay`` 0.99, Laplace smoothing ``eps``; under
  torch.distributed the statistics are all-reduced so every rank holds the same codebook.
- Dead-code restart (optional): codes whose EMA count falls below ``dead_threshold`` are
  re-seeded from random encoder outputs of the current batch (rank 0's choice, broadcast).
- The codebook is initialised from the first batch's encoder outputs.
"""

from __future__ import annotations

import torch
import torch.distributed as dist
from torch import nn

from .exceptions import NonFiniteInputError, ShapeError, TokenIndexError

__all__ = ["EMAVectorQuantizer"]


def _all_reduce(t: torch.Tensor) -> torch.Tensor:
    if dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1:
        dist.all_reduce(t)
    return t


def _broadcast(t: torch.Tensor) -> torch.Tensor:
    if dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1:
        dist.broadcast(t, src=0)
    return t


class EMAVectorQuantizer(nn.Module):
    """Learned (K, dim) codebook updated by exponential moving averages.

    Args:
        codebook_size: K.
        dim: code dimension.
        decay: EMA decay of counts and sums.
        eps: Laplace smoothing of the counts.
        restart_dead: re-seed codes with EMA count below ``dead_threshold``.
        dead_threshold: EMA count under which a code is dead [assignments].
    """

    def __init__(
        self,
        codebook_size: int,
        dim: int,
        *,
        decay: float = 0.99,
        eps: float = 1e-5,
        restart_dead: bool = True,
        dead_threshold: float = 1.0,
    ) -> None:
        super().__init__()
        if codebook_size < 2 or dim < 1:
            raise ShapeError(f"need codebook_size >= 2 and dim >= 1, got {codebook_size}, {dim}")
        if not 0.0 < decay < 1.0:
            raise ShapeError(f"EMA decay must lie in (0, 1), got {decay}")
        self.codebook_size = codebook_size
        self.dim = dim
        self.decay = decay
        self.eps = eps
        self.restart_dead = restart_dead
        self.dead_threshold = dead_threshold
        self.frozen = False  # True: ema_update does nothing (decoder-only fine-tunes)
        self.register_buffer("embed", torch.randn(codebook_size, dim) * 0.1)
        self.register_buffer("ema_count", torch.ones(codebook_size))
        self.register_buffer("ema_sum", self.embed.clone())
        self.register_buffer("initialised", torch.tensor(False))

    def extra_repr(self) -> str:
        return f"codebook_size={self.codebook_size}, dim={self.dim}, decay={self.decay}"

    @property
    def codebook(self) -> torch.Tensor:
        """The learned codebook. Shape (K, dim)."""
        return self.embed

    def _check_latent(self, z: torch.Tensor) -> None:
        if z.ndim < 1 or z.shape[-1] != self.dim:
            raise ShapeError(f"VQ latent must end in dim={self.dim}, got shape {tuple(z.shape)}")
        if not torch.isfinite(z).all():
            raise NonFiniteInputError("VQ latent contains NaN or inf")

    def nearest_indices(self, vectors: torch.Tensor) -> torch.Tensor:
        """Id of the nearest codebook row (squared L2). Shape (..., dim) -> (...,), long."""
        self._check_latent(vectors)
        flat = vectors.reshape(-1, self.dim).float()
        d2 = (
            flat.pow(2).sum(-1, keepdim=True)
            - 2 * flat @ self.embed.float().T
            + self.embed.float().pow(2).sum(-1)[None]
        )  # (N, K)
        return d2.argmin(-1).reshape(vectors.shape[:-1])

    def quantize(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(z_hat, indices)``: nearest codes (straight-through) (..., dim) and ids (...,)."""
        indices = self.nearest_indices(z)
        e = self.embed[indices].to(z.dtype)
        return z + (e - z).detach(), indices

    def commitment_loss(
        self, z: torch.Tensor, z_hat: torch.Tensor, mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Mean of ``(z - sg(z_hat))^2`` over valid positions and dimensions."""
        sq = (z - z_hat.detach()).pow(2)
        if mask is None:
            return sq.mean()
        m = mask.to(sq.dtype).unsqueeze(-1)
        return (sq * m).sum() / (m.sum() * self.dim).clamp_min(1.0)

    def indices_to_codes(self, indices: torch.Tensor) -> torch.Tensor:
        """Codebook rows of token ids. Shape (...,) -> (..., dim)."""
        if indices.dtype.is_floating_point or indices.dtype == torch.bool:
            raise TokenIndexError(f"token ids must be integers, got dtype {indices.dtype}")
        if indices.numel() and (indices.min() < 0 or indices.max() >= self.codebook_size):
            bad = indices[(indices < 0) | (indices >= self.codebook_size)][0].item()
            raise TokenIndexError(
                f"token id {bad} outside the VQ vocabulary [0, {self.codebook_size})"
            )
        return self.embed[indices.long()]

    @torch.no_grad()
    def ema_update(
        self, z: torch.Tensor, indices: torch.Tensor, mask: torch.Tensor | None = None
    ) -> None:
        """One EMA step from the valid latents ``z`` (..., dim) and their ids (...,); nothing
        while :attr:`frozen` (the codebook, hence every token, stays as it is)."""
        if self.frozen:
            return
        flat = z.detach().reshape(-1, self.dim).float()
        ids = indices.reshape(-1)
        if mask is not None:
            keep = mask.reshape(-1).bool()
            flat, ids = flat[keep], ids[keep]
        if not bool(self.initialised):
            self._init_from(flat)
            return
        onehot = torch.zeros(flat.shape[0], self.codebook_size, device=flat.device)
        onehot[torch.arange(flat.shape[0], device=flat.device), ids] = 1.0
        count = _all_reduce(onehot.sum(0))  # (K,)
        total = _all_reduce(onehot.T @ flat)  # (K, dim)
        self.ema_count.mul_(self.decay).add_(count, alpha=1 - self.decay)
        self.ema_sum.mul_(self.decay).add_(total, alpha=1 - self.decay)
        n = self.ema_count.sum()
        smoothed = (self.ema_count + self.eps) / (n + self.codebook_size * self.eps) * n
        self.embed.copy_(self.ema_sum / smoothed[:, None])
        if self.restart_dead and flat.shape[0] > 0:
            dead = self.ema_count < self.dead_threshold
            if dead.any():
                pick = torch.randint(0, flat.shape[0], (self.codebook_size,), device=flat.device)
                fresh = _broadcast(flat[pick].contiguous())
                self.embed[dead] = fresh[dead]
                self.ema_sum[dead] = fresh[dead]
                self.ema_count[dead] = 1.0

    def _init_from(self, flat: torch.Tensor) -> None:
        if flat.shape[0] == 0:
            return
        pick = torch.randint(0, flat.shape[0], (self.codebook_size,), device=flat.device)
        fresh = _broadcast(flat[pick].contiguous())
        self.embed.copy_(fresh)
        self.ema_sum.copy_(fresh)
        self.ema_count.fill_(1.0)
        self.initialised.fill_(True)
