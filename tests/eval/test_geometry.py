"""DTW-JPE / DTW-PA-JPE: invariances, hand-computed cases, FK wrapper, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.motion.fk import BuiltinSkeleton
from robostar_eval.exceptions import InvalidInputError, MismatchError
from robostar_eval.geometry import (
    MetricJoints,
    geometry_scores,
    jpe_cost_matrix,
    sequence_costs,
)
from tests.eval._motions import motion_set


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _transform(j: MetricJoints, fn) -> MetricJoints:
    return MetricJoints(
        body=fn(j.body),
        root=fn(j.root[:, None])[:, 0],
        body_fit=fn(j.body_fit),
        left_hand=fn(j.left_hand),
        right_hand=fn(j.right_hand),
    )


@pytest.fixture(scope="module")
def pairs() -> tuple[list[MetricJoints], list[MetricJoints]]:
    sk = BuiltinSkeleton()
    preds = [MetricJoints.from_motion(x, sk) for x in motion_set(10, 3)]
    gts = [MetricJoints.from_motion(x, sk) for x in motion_set(11, 3)]
    return preds, gts


def test_from_fk_takes_the_contract_points(pairs) -> None:
    p = pairs[0][0]
    assert p.body.shape == (p.n_frames, 12, 3)
    assert p.left_hand.shape == (p.n_frames, 21, 3)
    np.testing.assert_allclose(p.root, 0.0, atol=1e-12)  # FK puts the pelvis at the origin
    np.testing.assert_allclose(p.left_hand[:, 0], p.body[:, 5])  # hand keypoint 0 = L wrist


def test_identical_sequences_score_zero(pairs) -> None:
    gts = pairs[1]
    s = geometry_scores(gts, gts).summary()
    assert s == pytest.approx({"pa_body": 0, "pa_hand": 0, "jpe_body": 0, "jpe_hand": 0}, abs=1e-4)


def test_pa_jpe_invariant_to_a_similarity_transform_of_the_prediction(pairs) -> None:
    preds, gts = pairs
    rng = np.random.default_rng(12)
    R, s, t = _rotation(rng), 1.7, np.array([0.3, -1.0, 2.0])
    moved = [_transform(p, lambda x: s * x @ R.T + t) for p in preds]
    a = geometry_scores(preds, gts).per_sequence
    b = geometry_scores(moved, gts).per_sequence
    for side in ("body", "left_hand", "right_hand"):
        np.testing.assert_allclose(b[f"pa/{side}"], a[f"pa/{side}"], rtol=1e-5)
    # ... but not JPE, which aligns translation only
    assert not np.allclose(b["jpe/body"], a["jpe/body"], rtol=1e-2)


def test_jpe_invariant_to_translation_only(pairs) -> None:
    preds, gts = pairs
    rng = np.random.default_rng(13)
    shift = [rng.normal(size=(p.n_frames, 1, 3)) for p in preds]  # a new offset every frame
    moved = [_transform(p, lambda x, d=d: x + d) for p, d in zip(preds, shift, strict=True)]
    a = geometry_scores(preds, gts).per_sequence
    b = geometry_scores(moved, gts).per_sequence
    for k in a:
        np.testing.assert_allclose(b[k], a[k], rtol=1e-5, atol=1e-9)
    R = _rotation(rng)
    rotated = [_transform(p, lambda x: x @ R.T) for p in preds]
    c = geometry_scores(rotated, gts).per_sequence
    for side in ("body", "left_hand", "right_hand"):
        assert not np.allclose(c[f"jpe/{side}"], a[f"jpe/{side}"], rtol=1e-2)
        np.testing.assert_allclose(c[f"pa/{side}"], a[f"pa/{side}"], rtol=1e-5)


def test_jpe_hand_computed() -> None:
    # One joint, pred frames at x=0 and x=1 (anchor at the origin), GT frame at x=0.5.
    pred = np.array([[[0.0, 0, 0]], [[1.0, 0, 0]]])
    gt = np.array([[[0.5, 0, 0]]])
    c = jpe_cost_matrix(pred, gt, pred_anchor=np.zeros((2, 3)), gt_anchor=np.zeros((1, 3)))
    np.testing.assert_allclose(c, [[0.5], [0.5]])


def test_score_accumulates_over_the_path_not_averaged(pairs) -> None:
    # A constant 1 cm offset of the hand keypoints relative to the wrist: the hand JPE of
    # a sequence against itself is 0.01 m per matched frame, summed along the diagonal.
    gt = pairs[1][0]
    offset = np.zeros((1, 21, 3))
    offset[0, 1:, 0] = 0.01
    pred = MetricJoints(
        body=gt.body, root=gt.root, body_fit=gt.body_fit,
        left_hand=gt.left_hand + offset, right_hand=gt.right_hand + offset,
    )  # fmt: skip
    costs = sequence_costs(pred, gt)
    np.testing.assert_allclose(np.diag(costs["jpe/left_hand"]), 0.01 * 20 / 21, rtol=1e-5)
    per = geometry_scores([pred], [gt]).per_sequence
    assert per["jpe/left_hand"][0] <= gt.n_frames * 0.01 * 20 / 21 * (1 + 1e-6)
    assert per["jpe/left_hand"][0] > 0.01  # more than one frame's cost: not normalised


def test_native_lengths_and_hand_mean(pairs) -> None:
    preds, gts = pairs
    assert preds[0].n_frames != gts[0].n_frames
    g = geometry_scores(preds, gts)
    s = g.summary()
    ps = g.per_sequence
    assert s["pa_hand"] == pytest.approx(np.mean((ps["pa/left_hand"] + ps["pa/right_hand"]) / 2))
    assert set(g.seconds) == {"jpe_cost", "pa_cost", "dtw"}


def test_bad_input_raises(pairs) -> None:
    preds, gts = pairs
    with pytest.raises(MismatchError, match="2 predictions but 3"):
        geometry_scores(preds[:2], gts)
    with pytest.raises(InvalidInputError, match="no sequences"):
        geometry_scores([], [])
    bad = preds[0].body.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(InvalidInputError, match="body holds NaN"):
        MetricJoints(bad, preds[0].root, preds[0].body_fit, preds[0].left_hand, preds[0].right_hand)
    with pytest.raises(InvalidInputError, match=r"left_hand must have shape \(T>0, 21, 3\)"):
        MetricJoints(
            preds[0].body, preds[0].root, preds[0].body_fit, preds[0].left_hand[:, :20],
            preds[0].right_hand,
        )  # fmt: skip


def test_parallel_workers_give_the_same_scores(pairs) -> None:
    preds, gts = pairs
    a = geometry_scores(preds, gts, chunk=1).per_sequence
    b = geometry_scores(preds, gts, chunk=1, workers=2).per_sequence
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    with pytest.raises(InvalidInputError, match="workers must be >= 1"):
        geometry_scores(preds, gts, workers=0)


def test_jpe_cost_matrix_equals_a_direct_loop() -> None:
    rng = np.random.default_rng(14)
    p, g = rng.normal(size=(5, 21, 3)) * 0.1, rng.normal(size=(4, 21, 3)) * 0.1
    c = jpe_cost_matrix(p, g, pred_anchor=p[:, 0], gt_anchor=g[:, 0])
    for i in range(5):
        for j in range(4):
            want = np.linalg.norm((p[i] - p[i, 0]) - (g[j] - g[j, 0]), axis=1).mean()
            assert c[i, j] == pytest.approx(want, abs=1e-9)
