"""Finite Scalar Quantization (FSQ, Mentzer et al. 2024) as used per part in RoBoSTAR sec. 3.1.

Each latent vector ``u`` in R^{d_q} is bounded per dimension and rounded to one of ``n_j``
levels; the tuple of level digits is a mixed-radix token id in ``[0, K)``, ``K = prod n_j``.

Grid (symmetric, identical for odd and even ``n_j``): digit ``k_j in {0..n_j-1}`` has the code
value ``c_j = 2 k_j / (n_j - 1) - 1`` in [-1, 1]. The bounded projection is
``s_j = (tanh(u_j) + 1) / 2 * (n_j - 1)`` in (0, n_j - 1), rounded to the nearest digit with a
straight-through estimator (forward: rounded value; backward: identity).

Mixed-radix ids: ``id = sum_j k_j * prod_{i<j} n_i`` (dimension 0 is least significant); ids are
0-based. Paper levels: body (4, 4, 6) -> K = 96, hands (4, 6, 8) -> K = 192.

Commitment loss (paper weight 0.02). FSQ has no learned codebook to move, so "commitment" here
is the term that pulls the encoder's bounded latent onto the grid: the mean over valid positions
and dimensions of ``(bound(u) - sg(q))^2`` with both in code units [-1, 1], where ``q`` is the
quantized code and ``sg`` stops the gradient. It is zero exactly when every latent sits on a grid
point; its gradient flows into the encoder only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

from robostar_core.motion import layout

from .exceptions import (
    LevelsError,
    NonFiniteInputError,
    OffGridCodeError,
    ShapeError,
    TokenIndexError,
)

__all__ = ["BODY_LEVELS", "FSQ", "HAND_LEVELS"]

BODY_LEVELS: tuple[int, ...] = layout.BODY_FSQ_LEVELS  # K = 96
HAND_LEVELS: tuple[int, ...] = layout.HAND_FSQ_LEVELS  # K = 192

_GRID_TOL = 1e-4  # max |code - grid value| accepted by codes_to_indices, code units


class FSQ(nn.Module):
    """Finite scalar quantizer with an implicit (K, d_q) codebook.

    Args:
        levels: number of levels per dimension, each >= 2.
    """

    def __init__(self, levels: Sequence[int]) -> None:
        super().__init__()
        levels = tuple(levels)
        if not levels or any(
            not isinstance(n, int) or isinstance(n, bool) or n < 2 for n in levels
        ):
            raise LevelsError(f"FSQ levels must be a non-empty tuple of ints >= 2, got {levels!r}")
        self.levels = levels
        self.dim = len(levels)  # d_q
        self.codebook_size = math.prod(levels)  # K
        basis = [math.prod(levels[:j]) for j in range(self.dim)]
        self.register_buffer("_levels", torch.tensor(levels, dtype=torch.long), persistent=False)
        self.register_buffer("_basis", torch.tensor(basis, dtype=torch.long), persistent=False)
        self.register_buffer(
            "_codebook", self.indices_to_codes(torch.arange(self.codebook_size)), persistent=False
        )

    def extra_repr(self) -> str:
        return f"levels={self.levels}, codebook_size={self.codebook_size}"

    @property
    def codebook(self) -> torch.Tensor:
        """The implicit codebook: row ``k`` is the code of token id ``k``. Shape (K, d_q)."""
        return self._codebook

    # --- continuous -> discrete ---------------------------------------------------------------
    def _check_latent(self, z: torch.Tensor) -> None:
        if z.ndim < 1 or z.shape[-1] != self.dim:
            raise ShapeError(f"FSQ latent must end in d_q={self.dim}, got shape {tuple(z.shape)}")
        if not torch.isfinite(z).all():
            raise NonFiniteInputError("FSQ latent contains NaN or inf")

    def _scaled(self, z: torch.Tensor) -> torch.Tensor:
        """Bounded projection onto the digit interval (0, n_j - 1). Shape (..., d_q)."""
        half = (self._levels - 1).to(z.dtype) / 2
        return (torch.tanh(z) + 1) * half

    def bound(self, z: torch.Tensor) -> torch.Tensor:
        """Bounded (unrounded) latent in code units (-1, 1); the commitment loss target side."""
        return torch.tanh(z)

    def quantize(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Quantize latents.

        Args:
            z: unbounded latents, shape (..., d_q).

        Returns:
            ``(z_hat, indices)``: float32 codes in [-1, 1] with straight-through gradients,
            shape (..., d_q), and token ids in [0, K), shape (...,), dtype long.
        """
        self._check_latent(z)
        z = z.float()  # rounding boundaries in float32, also under bf16 autocast
        s = self._scaled(z)
        digits = torch.round(s)
        s_hat = s + (digits - s).detach()  # straight-through estimator
        z_hat = s_hat / ((self._levels - 1).to(z.dtype) / 2) - 1
        indices = (digits.long() * self._basis).sum(-1)
        return z_hat, indices

    def commitment_loss(
        self, z: torch.Tensor, z_hat: torch.Tensor, mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Mean of ``(bound(z) - sg(z_hat))^2`` over valid positions and dimensions.

        Args:
            z: unbounded latents (..., d_q); z_hat: their codes from :meth:`quantize`.
            mask: optional boolean validity mask of shape (...,); padded positions are ignored.
        """
        sq = (self.bound(z) - z_hat.detach()).pow(2)  # (..., d_q)
        if mask is None:
            return sq.mean()
        m = mask.to(sq.dtype).unsqueeze(-1)
        return (sq * m).sum() / (m.sum() * self.dim).clamp_min(1.0)

    # --- discrete <-> code vectors ------------------------------------------------------------
    def _check_indices(self, indices: torch.Tensor) -> None:
        if indices.dtype.is_floating_point or indices.dtype == torch.bool:
            raise TokenIndexError(f"token ids must be integers, got dtype {indices.dtype}")
        if indices.numel() and (indices.min() < 0 or indices.max() >= self.codebook_size):
            bad = indices[(indices < 0) | (indices >= self.codebook_size)][0].item()
            raise TokenIndexError(
                f"token id {bad} outside the FSQ vocabulary [0, {self.codebook_size})"
            )

    def indices_to_digits(self, indices: torch.Tensor) -> torch.Tensor:
        """Mixed-radix digits ``k_j`` of token ids. Shape (...,) -> (..., d_q), long."""
        self._check_indices(indices)
        return (indices.long().unsqueeze(-1) // self._basis) % self._levels

    def indices_to_codes(self, indices: torch.Tensor) -> torch.Tensor:
        """Dequantize token ids to code vectors in [-1, 1]. Shape (...,) -> (..., d_q), float32."""
        if not hasattr(self, "_codebook"):  # building the codebook itself
            levels = torch.tensor(self.levels)
            basis = torch.tensor([math.prod(self.levels[:j]) for j in range(self.dim)])
            digits = (indices.long().unsqueeze(-1) // basis) % levels
            return digits.float() / ((levels - 1).float() / 2) - 1
        self._check_indices(indices)
        return self._codebook[indices.long()]

    def codes_to_indices(self, codes: torch.Tensor) -> torch.Tensor:
        """Token ids of on-grid code vectors. Shape (..., d_q) -> (...,), long.

        Raises:
            OffGridCodeError: a component is further than 1e-4 from every grid value.
        """
        if codes.ndim < 1 or codes.shape[-1] != self.dim:
            raise ShapeError(f"codes must end in d_q={self.dim}, got shape {tuple(codes.shape)}")
        half = (self._levels - 1).to(torch.float32) / 2
        s = (codes.float() + 1) * half
        digits = torch.round(s)
        off = ((s - digits).abs() / half).amax() if codes.numel() else torch.tensor(0.0)
        if (
            not torch.isfinite(codes).all()
            or off > _GRID_TOL
            or (digits < 0).any()
            or (digits > self._levels - 1).any()
        ):
            raise OffGridCodeError(
                f"codes are not on the FSQ grid {self.levels} (max offset {float(off):.3g})"
            )
        return (digits.long() * self._basis).sum(-1)

    def nearest_indices(self, vectors: torch.Tensor) -> torch.Tensor:
        """Token id of the nearest valid code (squared L2 over the implicit codebook).

        This is the projection used to build coarse pyramid scales (paper eq. for z^(m,p)).
        Ties break towards the lower id. Shape (..., d_q) -> (...,), long.
        """
        if vectors.ndim < 1 or vectors.shape[-1] != self.dim:
            raise ShapeError(f"vectors must end in d_q={self.dim}, got {tuple(vectors.shape)}")
        if not torch.isfinite(vectors).all():
            raise NonFiniteInputError("vectors to project contain NaN or inf")
        flat = vectors.reshape(-1, self.dim).float()
        d2 = torch.cdist(flat, self._codebook.float()).pow(2)  # (N, K)
        return d2.argmin(-1).reshape(vectors.shape[:-1])
