"""Dynamic Degree, Magnitude Ratio and Freeze-tail: reference values and edge cases."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_eval.dynamics import (
    dynamics_scores,
    fit_reference,
    moving_average,
    tail_static_run,
    transition_magnitudes,
    zscore_stats,
)
from robostar_eval.exceptions import InvalidInputError, SequenceTooShortError
from tests.eval._motions import motion_set


@pytest.fixture(scope="module")
def gt() -> list[np.ndarray]:
    return motion_set(20, 24)


@pytest.fixture(scope="module")
def ref(gt):
    mean, std = zscore_stats(motion_set(21, 24))  # "training" statistics
    return fit_reference(gt, mean=mean, std=std)


def test_gt_against_itself(gt, ref) -> None:
    s = dynamics_scores(gt, ref)
    assert s.dynamic_degree == pytest.approx(0.8, abs=0.05)
    assert s.magnitude_ratio == pytest.approx(1.0, rel=1e-12)
    # Freeze-tail equals the GT's own rate: the held-pose sequences (every 4th) are frozen.
    assert s.freeze_tail == pytest.approx(np.mean(s.frozen))
    assert s.frozen[::4].all() and not s.frozen[1::4].any()


def test_constant_prediction_is_fully_frozen(gt, ref) -> None:
    frozen = [np.repeat(x[:1], len(x), axis=0) for x in gt]
    s = dynamics_scores(frozen, ref)
    assert s.dynamic_degree == 0.0
    assert s.magnitude_ratio == pytest.approx(0.0, abs=1e-9)
    assert s.freeze_tail == 1.0


def test_time_reversed_gt_keeps_magnitude_ratio(gt, ref) -> None:
    s = dynamics_scores([x[::-1] for x in gt], ref)
    assert s.magnitude_ratio == pytest.approx(1.0, rel=1e-9)
    assert s.dynamic_degree == pytest.approx(dynamics_scores(gt, ref).dynamic_degree)


def test_slowed_down_motion_has_lower_magnitude(gt, ref) -> None:
    slow = [np.repeat(x, 2, axis=0) for x in gt]  # half the speed
    assert dynamics_scores(slow, ref).magnitude_ratio < 0.7


def test_moving_average_edges_shrink() -> None:
    x = np.arange(6.0)[:, None]
    np.testing.assert_allclose(moving_average(x)[:, 0], [1.0, 1.5, 2.0, 3.0, 3.5, 4.0])
    np.testing.assert_allclose(moving_average(np.full((3, 2), 7.0)), 7.0)


def test_transition_magnitude_hand_computed() -> None:
    # A linear ramp of 1 std per frame in every dimension: interior transitions of the
    # smoothed signal are exactly 1 (in z units), edges (shrunk windows) 0.5.
    T = 9
    x = np.tile(np.arange(T, dtype=float)[:, None], (1, 133)) * 2.0
    r = transition_magnitudes(x, mean=np.zeros(133), std=np.full(133, 2.0))
    np.testing.assert_allclose(r, [0.5, 0.5, 1, 1, 1, 1, 0.5, 0.5])


def test_sigma_floor_avoids_division_by_zero() -> None:
    x = np.zeros((5, 133))
    x[:, 0] = np.arange(5) * 1e-9
    r = transition_magnitudes(x, mean=np.zeros(133), std=np.zeros(133))
    assert np.all(np.isfinite(r)) and r.max() > 0


def test_tail_static_run() -> None:
    assert tail_static_run(np.array([1.0, 0.1, 0.1]), tau=0.5) == 2
    assert tail_static_run(np.array([0.1, 0.1]), tau=0.5) == 2
    assert tail_static_run(np.array([0.1, 1.0]), tau=0.5) == 0
    assert tail_static_run(np.array([1.0, 0.5]), tau=0.5) == 1  # r <= tau counts as static


def test_bad_input_raises(gt, ref) -> None:
    with pytest.raises(SequenceTooShortError, match="sequence 1: motion 0 has 1 frame"):
        dynamics_scores([gt[0], gt[0][:1]], ref)
    with pytest.raises(InvalidInputError, match=r"must be \(T, 133\)"):
        dynamics_scores([np.zeros((5, 132))], ref)
    nan = gt[0].copy()
    nan[3, 7] = np.nan
    with pytest.raises(InvalidInputError, match="NaN"):
        dynamics_scores([nan], ref)
    with pytest.raises(InvalidInputError, match="no motions"):
        dynamics_scores([], ref)
    with pytest.raises(InvalidInputError, match="static"):
        fit_reference([np.zeros((4, 133))], mean=np.zeros(133), std=np.ones(133))


def test_reference_json_round_trip(ref) -> None:
    back = type(ref).from_json(ref.to_json())
    assert back.tau == ref.tau and back.gt_mean_magnitude == ref.gt_mean_magnitude
    np.testing.assert_array_equal(back.std, ref.std)


def test_constant_dimensions_can_be_dropped(gt) -> None:
    const = [x.copy() for x in gt]
    for x in const:
        x[:, 11] = 0.0  # a joint axis that never moves in the data
    mean, std = zscore_stats(const)
    noisy = [x.copy() for x in const]
    for i, x in enumerate(noisy):
        x[:, 11] = 1e-4 * np.random.default_rng(i).normal(size=len(x))
    paper = fit_reference(const, mean=mean, std=std)
    assert dynamics_scores(noisy, paper).magnitude_ratio > 100  # 1e-4 / 1e-8 swamps r
    dropped = fit_reference(const, mean=mean, std=std, drop_constant=True)
    assert dropped.dims.sum() == 132
    assert dynamics_scores(noisy, dropped).magnitude_ratio == pytest.approx(1.0)
    back = type(dropped).from_json(dropped.to_json())
    np.testing.assert_array_equal(back.dims, dropped.dims)
