import numpy as np
import pytest

from robostar_core.motion import layout
from robostar_core.motion.arm_ik import solve_arm
from robostar_core.motion.errors import MotionShapeError
from robostar_core.motion.fk import BuiltinSkeleton

SK = BuiltinSkeleton()


def _pack(sol, side):
    x = np.zeros((sol["shoulder"].shape[0], layout.DIM), np.float32)
    for joint in ("shoulder", "elbow", "wrist"):
        i = layout.BODY_JOINT_NAMES.index(f"{side}_{joint}") * 3
        x[:, i : i + 3] = sol[joint]
    return x


def _targets(side, n=64, seed=0):
    rng = np.random.default_rng(seed)
    s = 1.0 if side == "left" else -1.0
    return np.stack(
        [s * rng.uniform(-0.05, 0.3, n), rng.uniform(0.0, 0.65, n), rng.uniform(0.15, 0.4, n)],
        axis=1,
    )


@pytest.mark.parametrize("side", ["left", "right"])
def test_fk_reaches_ik_targets(side):
    tgt = _targets(side)
    shoulder = SK.rest_positions()[SK.names.index(f"{side}_shoulder")]
    tgt = tgt[np.linalg.norm(tgt - shoulder, axis=1) < 0.48]  # reach ~0.52 m
    assert len(tgt) > 30
    sol = solve_arm(tgt, side=side, twist=0.3, flexion=-0.2)
    fk = SK.forward(_pack(sol, side))
    err = np.linalg.norm(fk.joint(f"{side}_wrist") - tgt, axis=1)
    assert err.max() < 1e-3
    np.testing.assert_allclose(sol["reached"], err, atol=1e-6)


@pytest.mark.parametrize("side", ["left", "right"])
def test_neutral_twist_is_thumb_up_palm_medial(side):
    s = 1.0 if side == "left" else -1.0
    # forearm pointing forward at chest height
    sol = solve_arm(np.array([[s * 0.18, 0.2, 0.35]]), side=side, twist=0.0)
    fk = SK.forward(_pack(sol, side))
    palm = fk.wrist_rotation(side)[0] @ np.array([0.0, -1.0, 0.0])  # rest palm normal
    assert -s * palm[0] > 0.7  # faces the midline
    thumb = fk.joint(f"{side}_thumb1")[0] - fk.joint(f"{side}_wrist")[0]
    pinky = fk.joint(f"{side}_pinky1")[0] - fk.joint(f"{side}_wrist")[0]
    assert thumb[1] > pinky[1]  # thumb above the little finger
    # supination turns the palm up
    up = SK.forward(_pack(solve_arm(np.array([[s * 0.18, 0.2, 0.35]]), side=side, twist=1.5), side))
    assert (up.wrist_rotation(side)[0] @ np.array([0.0, -1.0, 0.0]))[1] > 0.7


def test_elbow_hangs_below_the_shoulder_for_chest_targets():
    sol = solve_arm(_targets("right", seed=3) * [1, 0.6, 1], side="right")
    fk = SK.forward(_pack(sol, "right"))
    assert (fk.joint("right_elbow")[:, 1] < fk.joint("right_shoulder")[:, 1]).all()


def test_unreachable_targets_are_clamped_and_bad_shape_raises():
    sol = solve_arm(np.array([[3.0, 0.0, 0.0]]), side="left")
    assert np.isfinite(sol["shoulder"]).all() and sol["reached"][0] > 1.0
    with pytest.raises(MotionShapeError):
        solve_arm(np.zeros((4, 2)), side="left")


@pytest.mark.parametrize("side", ["left", "right"])
def test_ik_with_collar_rotation(side):
    tgt = _targets(side, n=64, seed=5)
    shoulder = SK.rest_positions()[SK.names.index(f"{side}_shoulder")]
    tgt = tgt[np.linalg.norm(tgt - shoulder, axis=1) < 0.44]
    collar = np.array([0.05, -0.1, 0.15])
    sol = solve_arm(tgt, side=side, collar=collar)
    x = _pack(sol, side)
    i = layout.BODY_JOINT_NAMES.index(f"{side}_collar") * 3
    x[:, i : i + 3] = collar
    err = np.linalg.norm(SK.forward(x).joint(f"{side}_wrist") - tgt, axis=1)
    assert err.max() < 1e-3
