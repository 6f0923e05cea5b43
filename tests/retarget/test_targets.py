"""Task-space targets: morphology scaling, torso-frame invariance, palm-frame conventions."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.motion import layout
from robostar_core.motion.fk import BuiltinSkeleton, FKResult
from robostar_core.motion.hand import BUILTIN_HAND_MEAN
from robostar_retarget import (
    ArmAnchors,
    HumanTargets,
    TargetShapeError,
    load_robot,
    targets_from_fk,
)
from robostar_retarget.targets import R_PALM_AT_HUMAN_REST


@pytest.fixture(scope="module")
def anchors():
    model, spec = load_robot()
    return ArmAnchors.from_model(model, spec)


def _fk(x: np.ndarray) -> FKResult:
    return BuiltinSkeleton().forward(x)


def _rest_with_flat_hands() -> np.ndarray:
    x = np.zeros((1, layout.DIM), np.float32)
    x[0, layout.LEFT_HAND] = -BUILTIN_HAND_MEAN["left"]
    x[0, layout.RIGHT_HAND] = -BUILTIN_HAND_MEAN["right"]
    return x


def test_segments_get_robot_lengths_and_human_directions(anchors):
    rng = np.random.default_rng(0)
    x = (0.5 * rng.standard_normal((5, layout.DIM))).astype(np.float32)
    tg = targets_from_fk(_fk(x), anchors)
    for i in range(2):
        upper = np.linalg.norm(tg.elbow[:, i] - anchors.shoulder[i], axis=-1)
        fore = np.linalg.norm(tg.wrist[:, i] - tg.elbow[:, i], axis=-1)
        np.testing.assert_allclose(upper, anchors.upper_arm[i], rtol=1e-9)
        np.testing.assert_allclose(fore, anchors.forearm[i], rtol=1e-9)
    R = tg.wrist_rotation
    np.testing.assert_allclose(
        R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-9
    )


def test_rest_t_pose_points_the_arms_sideways_palms_down(anchors):
    tg = targets_from_fk(_fk(_rest_with_flat_hands()), anchors)
    d_left = tg.wrist[0, 0] - anchors.shoulder[0]
    d_right = tg.wrist[0, 1] - anchors.shoulder[1]
    assert d_left[1] > 0.3 and d_right[1] < -0.3  # robot +y is the body's left
    assert abs(d_left[0]) < 0.05 and abs(d_left[2]) < 0.05
    for i, side in enumerate(("left", "right")):
        np.testing.assert_allclose(tg.wrist_rotation[0, i], R_PALM_AT_HUMAN_REST[side], atol=1e-9)
        assert R_PALM_AT_HUMAN_REST[side][:, 0] @ [0, 0, -1] == pytest.approx(1.0)  # palmar down


def test_flat_hand_points_distally_with_thumb_radial(anchors):
    tg = targets_from_fk(_fk(_rest_with_flat_hands()), anchors)
    for i, radial_sign in ((0, -1.0), (1, 1.0)):  # left palm +y is ulnar (mirrored hand)
        kp = tg.hand[0, i]
        middle_tip = kp[12]  # wrist, thumb(4), index(4), middle j1-3, tip -> index 12
        assert middle_tip[2] > 0.15 and np.abs(middle_tip[:2]).max() < 0.03
        thumb_tip = kp[4]
        assert radial_sign * thumb_tip[1] > 0.03


def test_targets_are_invariant_to_a_rigid_motion_of_the_human(anchors):
    rng = np.random.default_rng(1)
    x = (0.4 * rng.standard_normal((4, layout.DIM))).astype(np.float32)
    fk = _fk(x)
    a = rng.standard_normal(3)
    c, s = np.cos(1.0), np.sin(1.0)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]) / np.linalg.norm(a)
    R = np.eye(3) + s * K + (1 - c) * K @ K
    moved = FKResult(
        positions=fk.positions @ R.T + np.array([0.3, -1.0, 2.0]),
        rotations=R @ fk.rotations,
        names=fk.names,
    )
    t0, t1 = targets_from_fk(fk, anchors), targets_from_fk(moved, anchors)
    for name in ("elbow", "wrist", "wrist_rotation", "hand"):
        np.testing.assert_allclose(getattr(t1, name), getattr(t0, name), atol=1e-9)


def test_bad_shapes_raise_and_non_finite_frames_are_invalid():
    with pytest.raises(TargetShapeError, match="wrist"):
        HumanTargets(elbow=np.zeros((2, 2, 3)), wrist=np.zeros((3, 2, 3)),
                     wrist_rotation=np.zeros((2, 2, 3, 3)))  # fmt: skip
    e = np.zeros((3, 2, 3))
    e[1, 0, 2] = np.nan
    tg = HumanTargets(elbow=e, wrist=np.zeros((3, 2, 3)), wrist_rotation=np.zeros((3, 2, 3, 3)))
    np.testing.assert_array_equal(tg.valid, [True, False, True])
