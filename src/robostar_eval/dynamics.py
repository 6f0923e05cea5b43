"""Motion dynamics: Dynamic Degree, Magnitude Ratio and Freeze-tail (paper appendix A.5).

All three are computed on the native-length, z-normalised 133-D representation:

1. ``x~ = (x - mu) / max(sigma, 1e-8)`` per dimension (mu, sigma: dataset statistics,
   by default of the training split);
2. a centred five-frame moving average. **Edges**: the window shrinks to the frames that
   exist (frame t averages frames max(0, t-2) .. min(T-1, t+2)), so a constant sequence stays
   constant and the filter is symmetric under time reversal;
3. transition magnitudes ``r_t = sqrt(|x_{t+1} - x_t|^2 / D)``, D = 133, t = 0 .. T-2;
4. ``tau`` = 20th percentile (linear interpolation) of all GT transitions pooled;
5. Dynamic Degree = mean over sequences of the fraction of r_t > tau (reference ~0.8);
   Magnitude Ratio = mean_i M_i(pred) / mean_i M_i(GT), M_i the mean r of sequence i
   (reference 1); Freeze-tail = fraction of sequences whose terminal run of r_t <= tau
   covers >= 25 % of their T-1 transitions (lower is better).

Sequences need at least 2 frames (one transition).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from robostar_core.motion import layout
from robostar_eval.exceptions import InvalidInputError, SequenceTooShortError

__all__ = [
    "DynamicsReference",
    "DynamicsScores",
    "dynamics_scores",
    "fit_reference",
    "moving_average",
    "tail_static_run",
    "transition_magnitudes",
    "zscore_stats",
]

SIGMA_FLOOR = 1e-8
WINDOW = 5
TAU_QUANTILE = 0.20
FREEZE_FRACTION = 0.25


def _check_motion(x: np.ndarray, k: int = 0) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != layout.DIM:
        raise InvalidInputError(f"motion {k} must be (T, {layout.DIM}), got {x.shape}")
    if x.shape[0] < 2:
        raise SequenceTooShortError(f"motion {k} has {x.shape[0]} frame(s); dynamics need >= 2")
    if not np.all(np.isfinite(x)):
        raise InvalidInputError(f"motion {k} holds NaN or inf values")
    return x


def zscore_stats(motions: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Per-dimension mean and std (population) over all frames of ``motions`` (T_i, 133).

    Returns:
        mean (133,), std (133,) -- the std is *not* floored here; see :func:`transition_magnitudes`.
    """
    if len(motions) == 0:
        raise InvalidInputError("no motions to compute statistics from")
    frames = np.concatenate([np.asarray(m, dtype=np.float64) for m in motions], axis=0)
    if frames.ndim != 2 or frames.shape[1] != layout.DIM:
        raise InvalidInputError(f"motions must be (T, {layout.DIM}), got frames {frames.shape}")
    return frames.mean(axis=0), frames.std(axis=0)


def moving_average(x: np.ndarray, window: int = WINDOW) -> np.ndarray:
    """Centred moving average over time of (T, D) with a shrinking window at the edges."""
    if window < 1 or window % 2 == 0:
        raise InvalidInputError(f"window must be a positive odd number, got {window}")
    half = window // 2
    T = x.shape[0]
    csum = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)], axis=0)
    t = np.arange(T)
    lo = np.maximum(t - half, 0)
    hi = np.minimum(t + half, T - 1) + 1
    return (csum[hi] - csum[lo]) / (hi - lo)[:, None]


def transition_magnitudes(
    x: np.ndarray, mean: np.ndarray, std: np.ndarray, *, dims: np.ndarray | None = None
) -> np.ndarray:
    """Transition magnitudes r_t of one (T, 133) motion -> (T-1,) (dimensionless).

    Args:
        dims: optional (133,) bool mask of the dimensions used (D = their count); default all
            133 (the paper).
    """
    x = _check_motion(x)
    z = (x - mean) / np.maximum(std, SIGMA_FLOOR)
    if dims is not None:
        z = z[:, dims]
    xbar = moving_average(z)
    d = np.diff(xbar, axis=0)
    return np.sqrt((d * d).sum(axis=1) / z.shape[1])


def tail_static_run(r: np.ndarray, tau: float) -> int:
    """K_tail: number of consecutive transitions r <= tau at the end of the sequence."""
    moving = np.flatnonzero(r > tau)
    return len(r) if moving.size == 0 else len(r) - 1 - int(moving[-1])


@dataclass(frozen=True)
class DynamicsReference:
    """What the GT side of the dynamics metrics fixes: statistics, tau, GT magnitude.

    Attributes:
        mean, std: (133,) z-normalisation statistics.
        tau: 20th percentile of the GT transition magnitudes.
        gt_mean_magnitude: (1/N) sum_i M_i over the GT sequences.
        dims: (133,) bool mask of the dimensions in r, or ``None`` for all 133 (paper).
    """

    mean: np.ndarray
    std: np.ndarray
    tau: float
    gt_mean_magnitude: float
    dims: np.ndarray | None = None

    def to_json(self) -> dict:
        """JSON-serialisable dict (arrays as lists)."""
        d = asdict(self)
        d["mean"], d["std"] = self.mean.tolist(), self.std.tolist()
        d["dims"] = None if self.dims is None else self.dims.tolist()
        return d

    @classmethod
    def from_json(cls, d: dict) -> DynamicsReference:
        """Inverse of :meth:`to_json`."""
        return cls(
            mean=np.asarray(d["mean"], dtype=np.float64),
            std=np.asarray(d["std"], dtype=np.float64),
            tau=float(d["tau"]),
            gt_mean_magnitude=float(d["gt_mean_magnitude"]),
            dims=None if d.get("dims") is None else np.asarray(d["dims"], dtype=bool),
        )


def fit_reference(
    gt_motions: Sequence[np.ndarray],
    *,
    mean: np.ndarray,
    std: np.ndarray,
    drop_constant: bool = False,
) -> DynamicsReference:
    """Calibrate tau and the GT magnitude on the GT sequences (T_i, 133), T_i >= 2.

    Args:
        mean, std: (133,) z-normalisation statistics (of the training split).
        drop_constant: leave out the dimensions whose ``std`` is <= the 1e-8 floor. Off by
            default (the paper's D = 133). On a corpus with constant dimensions (SynthSign
            never moves some joints) a prediction's tiny noise there is divided by 1e-8 and
            swamps r; dropping them is then the meaningful choice. No effect when no
            dimension is constant.
    """
    if len(gt_motions) == 0:
        raise InvalidInputError("no GT motions to calibrate the dynamics on")
    mean = np.asarray(mean, dtype=np.float64)
    std = np.asarray(std, dtype=np.float64)
    if mean.shape != (layout.DIM,) or std.shape != (layout.DIM,):
        raise InvalidInputError(f"mean/std must be ({layout.DIM},), got {mean.shape}, {std.shape}")
    dims = std > SIGMA_FLOOR if drop_constant else None
    if dims is not None and not dims.any():
        raise InvalidInputError("every dimension is constant: nothing left to measure")
    rs = [transition_magnitudes(m, mean, std, dims=dims) for m in gt_motions]
    tau = float(np.quantile(np.concatenate(rs), TAU_QUANTILE))
    gt_mag = float(np.mean([r.mean() for r in rs]))
    if gt_mag <= 0.0:
        raise InvalidInputError("every GT motion is static: the Magnitude Ratio is undefined")
    return DynamicsReference(mean=mean, std=std, tau=tau, gt_mean_magnitude=gt_mag, dims=dims)


@dataclass(frozen=True)
class DynamicsScores:
    """Dynamics of a set of sequences against a :class:`DynamicsReference`.

    Attributes:
        dynamic_degree: macro-averaged fraction of transitions with r > tau (GT ~0.8).
        magnitude_ratio: mean_i M_i / GT mean magnitude (GT 1).
        freeze_tail: fraction of sequences with K_tail / (T-1) >= 0.25 (lower is better).
        per_sequence_degree, per_sequence_magnitude: (N,) per-sequence values.
        frozen: (N,) bool, the sequences counted by Freeze-tail.
    """

    dynamic_degree: float
    magnitude_ratio: float
    freeze_tail: float
    per_sequence_degree: np.ndarray
    per_sequence_magnitude: np.ndarray
    frozen: np.ndarray

    def summary(self) -> dict[str, float]:
        """The three scalars by name."""
        return {
            "dynamic_degree": self.dynamic_degree,
            "magnitude_ratio": self.magnitude_ratio,
            "freeze_tail": self.freeze_tail,
        }


def dynamics_scores(motions: Sequence[np.ndarray], reference: DynamicsReference) -> DynamicsScores:
    """Dynamic Degree, Magnitude Ratio and Freeze-tail of ``motions`` (T_i, 133), T_i >= 2."""
    if len(motions) == 0:
        raise InvalidInputError("no motions to score")
    degree = np.empty(len(motions))
    magnitude = np.empty(len(motions))
    frozen = np.empty(len(motions), dtype=bool)
    for i, m in enumerate(motions):
        try:
            r = transition_magnitudes(m, reference.mean, reference.std, dims=reference.dims)
        except InvalidInputError as err:
            raise type(err)(f"sequence {i}: {err}") from None
        degree[i] = np.mean(r > reference.tau)
        magnitude[i] = r.mean()
        frozen[i] = tail_static_run(r, reference.tau) / len(r) >= FREEZE_FRACTION
    return DynamicsScores(
        dynamic_degree=float(degree.mean()),
        magnitude_ratio=float(magnitude.mean() / reference.gt_mean_magnitude),
        freeze_tail=float(frozen.mean()),
        per_sequence_degree=degree,
        per_sequence_magnitude=magnitude,
        frozen=frozen,
    )
