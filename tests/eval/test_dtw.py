"""DTW against a brute-force enumeration of every monotonic path."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_eval.dtw import dtw_cost, dtw_costs, dtw_path
from robostar_eval.exceptions import InvalidInputError


def _brute_force(cost: np.ndarray) -> float:
    """Minimum over all monotonic paths (0,0)->(N-1,M-1), enumerated recursively."""
    N, M = cost.shape
    best = np.inf

    def walk(i: int, j: int, acc: float) -> None:
        nonlocal best
        acc += cost[i, j]
        if (i, j) == (N - 1, M - 1):
            best = min(best, acc)
            return
        if i + 1 < N:
            walk(i + 1, j, acc)
        if j + 1 < M:
            walk(i, j + 1, acc)
        if i + 1 < N and j + 1 < M:
            walk(i + 1, j + 1, acc)

    walk(0, 0, 0.0)
    return best


def test_matches_brute_force_on_small_random_cases() -> None:
    rng = np.random.default_rng(0)
    costs = [rng.random((rng.integers(1, 6), rng.integers(1, 6))) for _ in range(60)]
    batched = dtw_costs(costs)
    for c, got in zip(costs, batched, strict=True):
        assert got == pytest.approx(_brute_force(c), rel=1e-12, abs=1e-12)


def test_batch_equals_one_at_a_time_with_mixed_lengths() -> None:
    rng = np.random.default_rng(1)
    costs = [rng.random((rng.integers(1, 40), rng.integers(1, 40))) for _ in range(25)]
    batched = dtw_costs(costs)
    single = [dtw_cost(c) for c in costs]
    np.testing.assert_allclose(batched, single, rtol=1e-12)


def test_path_is_monotonic_and_its_cost_sums_to_the_score() -> None:
    rng = np.random.default_rng(2)
    c = rng.random((9, 13))
    path, total = dtw_path(c)
    assert path[0] == (0, 0) and path[-1] == (8, 12)
    steps = np.diff(np.array(path), axis=0)
    assert {tuple(s) for s in steps} <= {(1, 0), (0, 1), (1, 1)}
    assert total == pytest.approx(sum(c[i, j] for i, j in path))
    assert total == pytest.approx(dtw_cost(c))


def test_hand_computed_case_is_not_length_normalised() -> None:
    # Identical sequences: the diagonal has zero cost, so the score is 0; a constant
    # offset of 1 everywhere costs the shortest path length max(N, M) = 4.
    a = np.arange(4.0)
    zero = np.abs(a[:, None] - a[None, :])
    assert dtw_cost(zero) == 0.0
    assert dtw_cost(np.ones((4, 3))) == 4.0


def test_bad_cost_matrices_raise() -> None:
    with pytest.raises(InvalidInputError, match="NaN"):
        dtw_cost(np.array([[0.0, np.nan]]))
    with pytest.raises(InvalidInputError, match="non-empty"):
        dtw_cost(np.zeros((0, 3)))
    with pytest.raises(InvalidInputError, match="2-D"):
        dtw_costs([np.zeros(3)])
