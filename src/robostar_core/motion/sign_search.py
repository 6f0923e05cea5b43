"""Searching a sign in a longer motion: subsequence DTW over per-frame joint features.

Used by the word-recall metric (does a generated motion sign every dictionary word of its
sentence? :mod:`robostar_eval.word_recall`); it lives in the core motion library so
that product code can search signs with the same definition.

* **Features** (:func:`sign_features`), per frame and in three parts (body, left hand, right
  hand), in one of two spaces:

  - ``"rotations"`` (default): the 133-D format's own joint rotations (axis-angle) of the 10
    upper-body joints and the 15 joints of each hand [rad]; independent of the signer's body
    proportions, so two signers' renderings of one sign stay close;
  - ``"joints"``: forward kinematics: the 12 metric body points (neck, shoulders, elbows,
    wrists, ears, eyes, nose) translated to the root (pelvis), and each hand's 21 keypoints
    translated to its wrist [m]: where the hands are, and their shape.
* **Frame cost** (:func:`frame_costs`): the mean distance over the body's points plus that over
  each hand's (in the features' unit: rad or m).
* **Subsequence DTW** (:func:`subsequence_dtw`): the query (a sign, rows) is matched whole; its
  matched span of the series (columns) starts and ends anywhere; steps (1, 0), (0, 1), (1, 1).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.errors import MotionError
from robostar_core.motion.fk import BuiltinSkeleton, Skeleton

__all__ = [
    "SPACES",
    "SignFeatures",
    "SignSearchError",
    "frame_costs",
    "search",
    "sign_features",
    "subsequence_dtw",
]

SignFeatures = tuple[np.ndarray, ...]
"""Body, left hand, right hand: (T, K_p, 3) each (rotations [rad] or points [m])."""


class SignSearchError(MotionError, ValueError):
    """Cost arrays or features of the wrong shape."""


SPACES = ("rotations", "joints")


def sign_features(
    data: np.ndarray, skeleton: Skeleton | None = None, *, space: str = "rotations"
) -> SignFeatures:
    """The per-frame features of a (T, 133) motion in ``space`` (see the module docstring;
    ``skeleton``: the FK backend of ``"joints"``, default :class:`BuiltinSkeleton`)."""
    x = np.asarray(data, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != layout.DIM or len(x) == 0:
        raise SignSearchError(f"a motion must be (T>0, {layout.DIM}), got {x.shape}")
    if space == "rotations":
        T = len(x)
        return tuple(
            x[:, s].reshape(T, -1, 3)
            for s in (layout.BODY_JOINTS, layout.LEFT_HAND, layout.RIGHT_HAND)
        )
    if space != "joints":
        raise SignSearchError(f"unknown feature space {space!r}; expected one of {SPACES}")
    fk = (skeleton or BuiltinSkeleton()).forward(x)
    body = fk.metric_body() - fk.joint("pelvis")[:, None]
    lh, rh = fk.hand_keypoints("left"), fk.hand_keypoints("right")
    return body, lh - lh[:, :1], rh - rh[:, :1]


def frame_costs(query: SignFeatures, series: SignFeatures) -> np.ndarray:
    """(N, M) cost between query frame i and series frame j [m]: the mean point distance of
    each part, summed. One batched matrix product per part (``|a|^2 + |b|^2 - 2 a.b`` per
    point, clipped at 0 before the square root), in float64."""
    total = None
    for q, s in zip(query, series, strict=True):
        a = np.ascontiguousarray(np.swapaxes(q, 0, 1), dtype=np.float64)  # (K, N, 3)
        b = np.ascontiguousarray(np.swapaxes(s, 0, 1), dtype=np.float64)  # (K, M, 3)
        sq = (a * a).sum(-1)[:, :, None] + (b * b).sum(-1)[:, None, :]
        sq -= 2.0 * a @ b.transpose(0, 2, 1)
        d = np.sqrt(np.maximum(sq, 0.0)).mean(axis=0)
        total = d if total is None else total + d
    if total is None:
        raise SignSearchError("no feature parts given")
    return total


def subsequence_dtw(
    costs: np.ndarray, lengths: Sequence[int] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Cheapest subsequence-DTW match of each query and the series column where it ends.

    Args:
        costs: (B, N, M) frame costs of B queries (rows, padded to N) against one series of M
            frames (columns); rows past a query's length are ignored.
        lengths: query lengths (default N for all).

    Returns:
        (B,) the minimum over start and end columns of the accumulated cost of a monotonic
        path that covers every query row (unit of ``costs``, not normalised), and (B,) the
        column where that path ends.

    Each row is solved in closed form: with ``t_j = c_ij + min(D_(i-1, j), D_(i-1, j-1))`` and
    the row's prefix sums ``S_j``, ``D_ij = S_j + min_(k<=j) (t_k - S_k)`` (horizontal steps
    add the costs they pass), so the loop runs over query rows only.
    """
    costs = np.asarray(costs, dtype=np.float64)
    if costs.ndim != 3 or 0 in costs.shape:
        raise SignSearchError(f"costs must be (B, N, M) and non-empty, got {costs.shape}")
    B, N = costs.shape[:2]
    lengths = np.full(B, N) if lengths is None else np.asarray(lengths, dtype=int)
    if lengths.shape != (B,) or lengths.min() < 1 or lengths.max() > N:
        raise SignSearchError(f"lengths must be {B} values in 1..{N}, got {lengths}")
    out, end = np.empty(B), np.empty(B, dtype=int)

    def finish(D: np.ndarray, i: int) -> None:
        done = lengths == i + 1
        if np.any(done):
            out[done] = D[done].min(axis=1)
            end[done] = D[done].argmin(axis=1)

    D = costs[:, 0].copy()  # free start: any column
    finish(D, 0)
    for i in range(1, N):
        c = np.where(np.isfinite(costs[:, i]), costs[:, i], 0.0)  # rows past a query's end
        diag = np.concatenate([np.full((B, 1), np.inf), D[:, :-1]], axis=1)
        t = c + np.minimum(D, diag)
        S = np.cumsum(c, axis=1)
        D = S + np.minimum.accumulate(t - S, axis=1)
        finish(D, i)
    return out, end


def search(queries: Sequence[SignFeatures], series: SignFeatures) -> tuple[np.ndarray, np.ndarray]:
    """Each query searched in the series: (Q,) cost per query frame [m] and (Q,) end frame."""
    if not queries:
        return np.empty(0), np.empty(0, dtype=int)
    lengths = [len(q[0]) for q in queries]
    stacked = tuple(np.concatenate([q[p] for q in queries]) for p in range(len(series)))
    flat = frame_costs(stacked, series)  # (sum of lengths, M)
    costs = np.full((len(queries), max(lengths), len(series[0])), np.inf)
    for b, (lo, n) in enumerate(zip(np.cumsum([0, *lengths[:-1]]), lengths, strict=True)):
        costs[b, :n] = flat[lo : lo + n]
    total, end = subsequence_dtw(costs, lengths)
    return total / np.asarray(lengths, dtype=np.float64), end
