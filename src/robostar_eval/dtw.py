"""Standard monotonic dynamic time warping over precomputed cost matrices.

Steps (1, 0), (0, 1) and (1, 1); the path starts at (0, 0) and ends at (N-1, M-1). The
score is the accumulated cost along the optimal path, *not* divided by its length
(paper A.5). Many cost matrices are solved at once by sweeping anti-diagonals: cells on
one anti-diagonal depend only on the two previous ones, so each sweep step is a handful of
vectorised numpy operations over the whole batch.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robostar_eval.exceptions import InvalidInputError

__all__ = ["dtw_cost", "dtw_costs", "dtw_path"]

_CHUNK_CELLS = 4_000_000  # skewed cells per batch chunk (~32 MB of float64)


def _check(cost: np.ndarray, k: int) -> np.ndarray:
    cost = np.asarray(cost, dtype=np.float64)
    if cost.ndim != 2 or cost.shape[0] == 0 or cost.shape[1] == 0:
        raise InvalidInputError(f"cost matrix {k} must be 2-D and non-empty, got {cost.shape}")
    if not np.all(np.isfinite(cost)):
        raise InvalidInputError(f"cost matrix {k} holds NaN or inf values")
    return cost


def dtw_costs(costs: Sequence[np.ndarray]) -> np.ndarray:
    """Accumulated cost of the optimal monotonic DTW path for each cost matrix.

    Args:
        costs: B cost matrices, each (N_b, M_b) with finite entries (any unit).

    Returns:
        (B,) accumulated costs, in the unit of the entries.
    """
    mats = [_check(c, k) for k, c in enumerate(costs)]
    out = np.empty(len(mats), dtype=np.float64)
    if not mats:
        return out
    # Bucket by total diagonal count so padding stays small, then chunk by memory.
    order = sorted(range(len(mats)), key=lambda b: mats[b].shape[0] + mats[b].shape[1])
    start = 0
    while start < len(order):
        stop = start + 1
        n_max, m_max = mats[order[start]].shape
        while stop < len(order):
            n2 = max(n_max, mats[order[stop]].shape[0])
            m2 = max(m_max, mats[order[stop]].shape[1])
            if (stop - start + 1) * (n2 + m2) * n2 > _CHUNK_CELLS:
                break
            n_max, m_max, stop = n2, m2, stop + 1
        idx = order[start:stop]
        out[idx] = _dtw_batch([mats[b] for b in idx], n_max, m_max)
        start = stop
    return out


def _dtw_batch(mats: list[np.ndarray], n_max: int, m_max: int) -> np.ndarray:
    B = len(mats)
    padded = np.full((B, n_max, m_max), np.inf)
    for b, c in enumerate(mats):
        padded[b, : c.shape[0], : c.shape[1]] = c
    n_diag = n_max + m_max - 1
    i = np.arange(n_max)[None, :]  # (1, n_max)
    j = np.arange(n_diag)[:, None] - i  # (n_diag, n_max): column of cell (k, i)
    valid = (j >= 0) & (j < m_max)
    # Skewed layout: skew[b, k, i] = cost[b, i, k - i] (inf outside the matrix).
    skew = np.where(valid[None], padded[:, i, np.clip(j, 0, m_max - 1)], np.inf)
    lengths_n = np.array([c.shape[0] for c in mats])
    last_diag = lengths_n + np.array([c.shape[1] for c in mats]) - 2
    result = np.empty(B)
    # Accumulated cost on the two previous anti-diagonals; slot 0 stands for row i = -1.
    prev2 = np.full((B, n_max + 1), np.inf)
    prev1 = np.full((B, n_max + 1), np.inf)
    prev1[:, 1] = skew[:, 0, 0]
    done = last_diag == 0
    result[done] = prev1[done, lengths_n[done]]
    cur = np.empty_like(prev1)
    cur[:, 0] = np.inf
    for k in range(1, n_diag):
        # D[i, j] = c + min(D[i-1, j] (k-1, i-1), D[i, j-1] (k-1, i), D[i-1, j-1] (k-2, i-1))
        np.minimum(prev1[:, :-1], prev1[:, 1:], out=cur[:, 1:])
        np.minimum(cur[:, 1:], prev2[:, :-1], out=cur[:, 1:])
        cur[:, 1:] += skew[:, k]
        done = last_diag == k
        if np.any(done):
            result[done] = cur[done, lengths_n[done]]
        prev2, prev1, cur = prev1, cur, prev2
    return result


def dtw_cost(cost: np.ndarray) -> float:
    """Accumulated cost of the optimal monotonic DTW path through one (N, M) cost matrix."""
    return float(dtw_costs([cost])[0])


def dtw_path(cost: np.ndarray) -> tuple[list[tuple[int, int]], float]:
    """Optimal monotonic DTW path and its accumulated cost for one (N, M) cost matrix.

    Returns:
        The path as (i, j) pairs from (0, 0) to (N-1, M-1), and its accumulated cost.
    """
    cost = _check(cost, 0)
    N, M = cost.shape
    D = np.full((N + 1, M + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, N + 1):
        for j in range(1, M + 1):
            D[i, j] = cost[i - 1, j - 1] + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])
    path = [(N - 1, M - 1)]
    i, j = N, M
    while (i, j) != (1, 1):
        steps = [(D[i - 1, j - 1], i - 1, j - 1), (D[i - 1, j], i - 1, j), (D[i, j - 1], i, j - 1)]
        _, i, j = min(steps)
        path.append((i - 1, j - 1))
    path.reverse()
    return path, float(D[N, M])
