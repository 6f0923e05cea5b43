"""Hand vector retargeting: Jacobians, self-reproduction, open hand and fist, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.motion import layout
from robostar_core.motion.hand import hand_pose, to_mean_relative
from robostar_retarget import Retargeter, TargetShapeError
from robostar_retarget.hand import HandModel, HandRetargetConfig, HandRetargeter
from robostar_retarget.hand_collision import segments

FLEXION_JOINTS = [4 * f + k for f in range(1, 5) for k in (0, 2, 3)]  # fingers 2-5: j1, j3, j4


@pytest.fixture(scope="module")
def rt():
    return Retargeter()


def _keypoints_of(hm: HandModel, q: np.ndarray) -> np.ndarray:
    pts = hm.forward(q[None])["points"][0]  # (5, 4, 3)
    kp = np.zeros((1, 21, 3))
    kp[0, 1:] = pts.reshape(20, 3)
    kp[0, 0] = [0.0, 0.0, -0.03]
    return kp


def test_point_jacobians_match_finite_differences(rt):
    hr = rt.hands["right"]
    q = np.random.default_rng(0).uniform(hr.hand.lower, hr.hand.upper)
    J = hr._point_jacobians(hr.hand.forward(q[None]))[0]
    eps = 1e-6
    base = hr.hand.forward(q[None])["points"][0, :, 1:]
    for i in range(20):
        dq = q.copy()
        dq[i] += eps
        num = (hr.hand.forward(dq[None])["points"][0, :, 1:] - base) / eps
        np.testing.assert_allclose(J[..., i], num, atol=1e-5)


@pytest.mark.parametrize("side", ["left", "right"])
def test_robot_hand_geometry_is_reproduced(rt, side):
    hr = HandRetargeter(rt.hands[side].hand, HandRetargetConfig(iterations=20))
    rng = np.random.default_rng(3)
    lo, hi = hr.hand.lower, hr.hand.upper
    col = hr.hand.collision
    free = []  # poses the hand can take: no checked pair closer than the margin
    while len(free) < 4:
        q = np.clip(rng.uniform(-0.2, 1.2, 20) * (hi > 0.5), lo, hi)
        pair_c, palm_c = col.clearances(segments(hr.hand.forward(q[None])))
        if min(pair_c.min(), palm_c.min()) > hr.config.collision_margin:
            free.append(q)
    for q in free:
        q_hat, tip_err = hr.solve(_keypoints_of(hr.hand, q))
        assert tip_err[0, 1:].max() < 1e-3  # fingers 2-5 [m]
        assert tip_err[0, 0] < 5e-3  # thumb: 4 oblique axes, a harder local problem
        assert np.all((q_hat >= lo) & (q_hat <= hi))


def _motion_with_hands(flexion: np.ndarray, opposition: float = 0.0) -> np.ndarray:
    x = np.zeros((1, layout.DIM), np.float32)
    for side, sl in (("left", layout.LEFT_HAND), ("right", layout.RIGHT_HAND)):
        flat = hand_pose(flexion, side=side, thumb_opposition=opposition)
        x[0, sl] = to_mean_relative(flat, side)
    return x


@pytest.mark.parametrize("side", ["left", "right"])
def test_open_hand_gives_straight_robot_fingers(rt, side):
    tg = rt.targets(_motion_with_hands(np.zeros(15)))
    q, tip_err = rt.hands[side].solve(tg.hand[:, ("left", "right").index(side)])
    assert np.abs(q[0, FLEXION_JOINTS]).max() < 0.2
    assert np.median(tip_err) < 3e-3


@pytest.mark.parametrize("side", ["left", "right"])
def test_fist_gives_fully_flexed_robot_fingers(rt, side):
    flex = np.r_[np.full(12, 1.5), 0.3, 0.6, 0.6]
    tg = rt.targets(_motion_with_hands(flex, opposition=0.6))
    hr = rt.hands[side]
    q, tip_err = hr.solve(tg.hand[:, ("left", "right").index(side)])
    # fully flexed, except where a fingertip meets the palm (the model's palm box stops it)
    assert q[0, FLEXION_JOINTS].min() > 1.0
    assert np.median(q[0, FLEXION_JOINTS]) > 1.4
    pair_c, palm_c = hr.hand.collision.clearances(segments(hr.hand.forward(q)))
    assert min(pair_c.min(), palm_c.min()) > -1e-3
    assert tip_err[0, 1:].max() < 0.02  # fingers 2-5 within 2 cm of the scaled target


def test_temporal_term_pulls_toward_the_previous_solution(rt):
    hr = rt.hands["right"]
    kp = rt.targets(_motion_with_hands(np.full(15, 0.6))).hand[:, 1]
    free, _ = hr.solve(kp)
    prev = np.clip(free + 0.3, hr.hand.lower, hr.hand.upper)
    strong = HandRetargeter(hr.hand, HandRetargetConfig(temporal_weight=50.0))
    pulled, _ = strong.solve(kp, q_prev=prev)
    assert np.linalg.norm(pulled - prev) < np.linalg.norm(free - prev)


def test_bad_keypoint_shape_raises(rt):
    with pytest.raises(TargetShapeError, match=r"\(B, 21, 3\)"):
        rt.hands["left"].solve(np.zeros((2, 20, 3)))


def test_select_branches_hand_computed():
    from robostar_retarget.hand import select_branches

    q = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])[..., None]  # (K=2, T=3, n=1)
    cost = np.array([[0.0, 5.0, 0.0], [1.0, 0.0, 1.0]])
    # staying on branch 1 costs 2; switching 0 -> 1 -> 0 costs 0 + 2 * weight
    np.testing.assert_array_equal(select_branches(q, cost, 10.0), [1, 1, 1])
    np.testing.assert_array_equal(select_branches(q, cost, 0.0), [0, 1, 0])
    # a start pose near branch 0 with a heavy weight keeps branch 0
    np.testing.assert_array_equal(
        select_branches(q, cost, 10.0, q_start=np.array([0.0])), [0, 0, 0]
    )


def test_sequence_solution_switches_branches_less_than_per_frame_minimum(rt):
    from robostar_data.synth.corpus import SynthSign

    motion = SynthSign(seed=0, n_sentences=60, n_oov=2).split("val")[0]
    kp = rt.targets(motion.data).hand[:, 1]
    hr = rt.hands["right"]
    Q, C, _ = hr.candidates(kp)
    t = np.arange(kp.shape[0])
    greedy = Q[C.argmin(axis=0), t]
    seq, _ = hr.solve_sequence(kp)
    k = np.array([np.argmin(np.abs(Q[:, i] - seq[i]).sum(-1)) for i in t])
    assert C[k, t].sum() <= 1.2 * C.min(axis=0).sum()  # consistency costs little accuracy

    def jumps(q):
        return int((np.abs(np.diff(q, axis=0)) > 0.5).sum())

    assert jumps(seq) <= jumps(greedy)


def test_compiled_kernel_matches_the_numpy_path(rt):
    pytest.importorskip("numba")
    from robostar_retarget import hand_kernel

    assert hand_kernel.AVAILABLE
    hm = rt.hands["right"].hand
    rng = np.random.default_rng(5)
    x = (0.4 * rng.standard_normal((12, 133))).astype(np.float32)
    kp = rt.targets(x).hand[:, 1]
    ref = HandRetargeter(hm, HandRetargetConfig(compiled=False))
    fast = HandRetargeter(hm, HandRetargetConfig(compiled=True))
    prev = np.clip(ref.solve(kp)[0] + 0.1, hm.lower, hm.upper)
    for kwargs in ({}, {"q_prev": prev}):
        qa, ea = ref.solve(kp, **kwargs)
        qb, eb = fast.solve(kp, **kwargs)
        np.testing.assert_allclose(qb, qa, atol=1e-9)
        np.testing.assert_allclose(eb, ea, atol=1e-12)
    Qa, Ca, _ = ref.candidates(kp)
    Qb, Cb, _ = fast.candidates(kp)
    np.testing.assert_allclose(Qb, Qa, atol=1e-9)
    np.testing.assert_allclose(Cb, Ca, rtol=1e-9)
