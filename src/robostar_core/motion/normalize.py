"""Per-dimension normalisation statistics (paper: ``(x - mean) / (std + eps)``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robostar_core.motion.errors import EmptyMotionError, NonFiniteMotionError, NormalizerError

DEFAULT_EPS = 1e-6
"""Added to the std before dividing. Dimensions that never vary in the fitting data (std 0,
e.g. unused expression coefficients) then map to ``(x - mean) / 1e-6``: exactly 0 on data like
the fitting set, and a loud, large value on data that differs there (never a division by 0)."""


class Normalizer:
    """Per-dimension standardisation over frames.

    ``apply(x) = (x - mean) / (std + eps)`` and ``invert(z) = z * (std + eps) + mean`` on arrays
    of shape (..., D); ``mean`` and ``std`` have shape (D,) and are float32.

    Args:
        mean, std: (D,) statistics (std >= 0).
        eps: added to std before dividing (see :data:`DEFAULT_EPS`).
    """

    def __init__(self, mean: np.ndarray, std: np.ndarray, *, eps: float = DEFAULT_EPS) -> None:
        mean = np.asarray(mean, dtype=np.float32)
        std = np.asarray(std, dtype=np.float32)
        if mean.ndim != 1 or mean.shape != std.shape:
            raise NormalizerError(
                f"mean and std must be 1-D of equal shape, got {mean.shape} and {std.shape}"
            )
        if not (np.isfinite(mean).all() and np.isfinite(std).all()) or (std < 0).any():
            raise NormalizerError("mean/std must be finite and std >= 0")
        if not np.isfinite(eps) or eps <= 0:
            raise NormalizerError(f"eps must be a finite positive number, got {eps!r}")
        self.mean = mean
        self.std = std
        self.eps = float(eps)

    @property
    def dim(self) -> int:
        """Feature dimension D."""
        return int(self.mean.shape[0])

    @classmethod
    def fit(cls, arrays: Sequence[np.ndarray], *, eps: float = DEFAULT_EPS) -> Normalizer:
        """Fit mean/std over all frames of a list of (T_i, D) arrays (population std, float64 sums).

        Raises:
            EmptyMotionError: no arrays or no frames at all.
            NormalizerError: arrays disagree in D or are not 2-D.
            NonFiniteMotionError: an array holds NaN/inf (the message gives its list index).
        """
        arrays = list(arrays)
        if not arrays:
            raise EmptyMotionError("Normalizer.fit needs at least one array")
        D = None
        n = 0
        s = None
        s2 = None
        for i, a in enumerate(arrays):
            a = np.asarray(a, dtype=np.float64)
            if a.ndim != 2:
                raise NormalizerError(f"array {i} must be 2-D (T, D), got shape {a.shape}")
            if D is None:
                D = a.shape[1]
                s = np.zeros(D)
                s2 = np.zeros(D)
            elif a.shape[1] != D:
                raise NormalizerError(f"array {i} has dim {a.shape[1]}, expected {D}")
            if not np.isfinite(a).all():
                raise NonFiniteMotionError(f"array {i} holds NaN or inf values")
            n += a.shape[0]
            s += a.sum(axis=0)
            s2 += (a * a).sum(axis=0)
        if n == 0:
            raise EmptyMotionError("Normalizer.fit got arrays with zero frames in total")
        mean = s / n
        var = np.maximum(s2 / n - mean**2, 0.0)
        return cls(mean, np.sqrt(var), eps=eps)

    def _check(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x)
        if x.shape[-1:] != (self.dim,):
            raise NormalizerError(f"expected last dimension {self.dim}, got shape {x.shape}")
        return x

    def apply(self, x: np.ndarray) -> np.ndarray:
        """(..., D) raw -> (..., D) normalised (float32)."""
        x = self._check(x)
        return ((x - self.mean) / (self.std + self.eps)).astype(np.float32)

    def invert(self, z: np.ndarray) -> np.ndarray:
        """(..., D) normalised -> (..., D) raw (float32); inverse of :meth:`apply`."""
        z = self._check(z)
        return (z * (self.std + self.eps) + self.mean).astype(np.float32)

    def save(self, path: str | Path) -> None:
        """Write ``mean``, ``std``, ``eps`` to an ``.npz`` file at ``path``."""
        np.savez(Path(path), mean=self.mean, std=self.std, eps=np.float64(self.eps))

    @classmethod
    def load(cls, path: str | Path) -> Normalizer:
        """Read a file written by :meth:`save`; raises :class:`NormalizerError` naming the file."""
        path = Path(path)
        try:
            with np.load(path) as f:
                return cls(f["mean"], f["std"], eps=float(f["eps"]))
        except (OSError, KeyError, ValueError) as exc:
            raise NormalizerError(f"cannot read normalizer statistics from {path}: {exc}") from None

    def __repr__(self) -> str:
        return f"Normalizer(dim={self.dim}, eps={self.eps:g})"
