import numpy as np
import pytest

from robostar_core.motion import layout
from robostar_core.motion.errors import MotionShapeError, UnknownJointError
from robostar_core.motion.fk import (
    LANDMARKS,
    METRIC_BODY_NAMES,
    SKELETON_JOINT_NAMES,
    BuiltinSkeleton,
    hand_keypoint_names,
)
from robostar_core.motion.hand import BUILTIN_HAND_MEAN, hand_pose, mirror_hand
from robostar_core.motion.skeleton_rest import (
    SMPLX_JOINT_NAMES,
    SMPLX_PARENTS,
    SMPLX_REST_JOINTS,
)

SK = BuiltinSkeleton()


def _random_motion(T=20, seed=0, scale=0.8):
    return np.random.default_rng(seed).normal(0, scale, (T, layout.DIM)).astype(np.float32)


def test_rest_pose_reproduces_table():
    rest = SK.rest_positions()
    np.testing.assert_allclose(rest[:55], SMPLX_REST_JOINTS - SMPLX_REST_JOINTS[0], atol=1e-12)
    # hand-checked rows of the Meshcapade SMPL-X add-on's template_J
    i = SMPLX_JOINT_NAMES.index("right_wrist")
    np.testing.assert_allclose(rest[i] + SMPLX_REST_JOINTS[0], [-0.6722, 0.0394, -0.0609])
    assert SMPLX_PARENTS[SMPLX_JOINT_NAMES.index("left_eye_smplhf")] == SMPLX_JOINT_NAMES.index(
        "head"
    )


def test_zero_motion_differs_from_rest_only_in_hands():
    f = SK.forward(np.zeros((1, 133), np.float32))
    rest = SK.rest_positions()
    body = [SKELETON_JOINT_NAMES.index(n) for n in METRIC_BODY_NAMES]
    np.testing.assert_allclose(f.positions[0, body], rest[body], atol=1e-12)
    tip = SKELETON_JOINT_NAMES.index("left_index_tip")
    assert np.linalg.norm(f.positions[0, tip] - rest[tip]) > 0.01  # mean hand is curled


def test_bone_lengths_preserved_under_random_poses():
    rest = SK.rest_positions()
    f = SK.forward(_random_motion(50, seed=1))
    pairs = [(j, p) for j, p in enumerate(SMPLX_PARENTS) if p >= 0]
    pairs += [
        (SKELETON_JOINT_NAMES.index(n), SMPLX_JOINT_NAMES.index(par))
        for n, (par, _) in LANDMARKS.items()
    ]
    for j, p in pairs:
        rest_len = np.linalg.norm(rest[j] - rest[p])
        lens = np.linalg.norm(f.positions[:, j] - f.positions[:, p], axis=-1)
        np.testing.assert_allclose(lens, rest_len, atol=1e-9)


def _subtree(root):
    out = {root}
    for j, p in enumerate(SMPLX_PARENTS):
        if p in out:
            out.add(j)
    return out


@pytest.mark.parametrize("joint", ["left_elbow", "right_shoulder", "neck", "left_index1"])
def test_rotating_a_parent_moves_only_its_subtree(joint):
    x = _random_motion(1, seed=2, scale=0.3)
    base = SK.forward(x).positions[0]
    j = SMPLX_JOINT_NAMES.index(joint)
    y = x.copy()
    if j in layout.BODY_JOINT_SMPLX_IDS:
        d = layout.BODY_JOINT_SMPLX_IDS.index(j) * 3
    else:
        d = 30 + layout.LEFT_HAND_SMPLX_IDS.index(j) * 3
    y[0, d : d + 3] += np.array([0.4, -0.3, 0.5], np.float32)
    moved = np.linalg.norm(SK.forward(y).positions[0] - base, axis=-1) > 1e-9
    sub = _subtree(j)
    in_sub = np.array(
        [(i in sub) if i < 55 else (SMPLX_JOINT_NAMES.index(LANDMARKS[n][0]) in sub)
         for i, n in enumerate(SKELETON_JOINT_NAMES)]
    )  # fmt: skip
    assert not moved[~in_sub].any()
    in_sub[j] = False  # the joint itself does not move
    assert moved[in_sub].all()


def test_rotations_are_world_from_joint():
    x = _random_motion(5, seed=3)
    f = SK.forward(x)
    # child position = parent position + R_parent @ rest offset
    rest = SK.rest_positions()
    j = SMPLX_JOINT_NAMES.index("left_wrist")
    p = SMPLX_PARENTS[j]
    pred = f.positions[:, p] + f.rotations[:, p] @ (rest[j] - rest[p])
    np.testing.assert_allclose(f.positions[:, j], pred, atol=1e-12)
    np.testing.assert_allclose(f.wrist_rotation("left"), f.rotations[:, j])


def test_elbow_flexion_hand_computed():
    # rotate the left shoulder by +90 deg about +z: the (+x pointing) arm points up (+y)
    x = np.zeros((1, 133), np.float32)
    x[0, 4 * 3 + 2] = np.pi / 2  # left_shoulder is body slot 4
    f = SK.forward(x)
    d = f.joint("left_wrist")[0] - f.joint("left_shoulder")[0]
    assert d[1] > 0.5 and abs(d[0]) < 0.1


def test_accessor_shapes_and_order():
    f = SK.forward(_random_motion(4))
    assert f.positions.shape == (4, 70, 3) and f.rotations.shape == (4, 70, 3, 3)
    assert f.metric_body().shape == (4, 12, 3)
    np.testing.assert_array_equal(f.metric_body()[:, 11], f.joint("nose"))
    kp = f.hand_keypoints("right")
    assert kp.shape == (4, 21, 3)
    np.testing.assert_array_equal(kp[:, 0], f.joint("right_wrist"))
    np.testing.assert_array_equal(kp[:, 4], f.joint("right_thumb_tip"))
    np.testing.assert_array_equal(kp[:, 20], f.joint("right_pinky_tip"))
    assert hand_keypoint_names("left")[5:9] == (
        "left_index1", "left_index2", "left_index3", "left_index_tip",
    )  # fmt: skip
    tf = f.torso_frame()
    np.testing.assert_array_equal(tf[:, :3, 3], f.joint("spine3"))
    np.testing.assert_allclose(tf[:, 3], np.broadcast_to([0, 0, 0, 1.0], (4, 4)))


def test_frame_convention_left_is_plus_x_forward_is_plus_z():
    f = SK.forward(np.zeros((1, 133), np.float32))
    assert f.joint("left_shoulder")[0, 0] > 0 > f.joint("right_shoulder")[0, 0]
    assert f.joint("nose")[0, 2] > f.joint("head")[0, 2]
    np.testing.assert_allclose(f.joint("pelvis"), 0)


def test_bad_input_raises_named_errors():
    with pytest.raises(MotionShapeError):
        SK.forward(np.zeros((3, 130)))
    f = SK.forward(np.zeros((1, 133)))
    with pytest.raises(UnknownJointError, match="left_elbw"):
        f.joint("left_elbw")
    with pytest.raises(UnknownJointError, match="middle"):
        f.hand_keypoints("middle")


def test_hand_mirror_symmetry():
    # a mirrored hand pose on the right gives the x-mirrored keypoints of the left
    rng = np.random.default_rng(4)
    flex = rng.uniform(0, 1.2, 15)
    x = np.zeros((1, 133), np.float32)
    x[0, layout.LEFT_HAND] = hand_pose(flex) - BUILTIN_HAND_MEAN["left"]
    x[0, layout.RIGHT_HAND] = hand_pose(flex, side="right") - BUILTIN_HAND_MEAN["right"]
    f = SK.forward(x)
    lw, rw = f.hand_keypoints("left")[0], f.hand_keypoints("right")[0]
    # the finger joints (not the wrists) of the rest skeleton are mirror images to ~1e-6 m
    rel_l = lw[1:] - lw[5]
    rel_r = rw[1:] - rw[5]
    np.testing.assert_allclose(rel_r * [-1, 1, 1], rel_l, atol=1e-4)
    np.testing.assert_allclose(mirror_hand(mirror_hand(x[0, 30:75])), x[0, 30:75])


def test_flexion_curls_toward_palm():
    x = np.zeros((1, 133), np.float32)
    flex = np.zeros(15)
    flex[[0, 1, 2]] = 0.8  # index
    x[0, layout.LEFT_HAND] = hand_pose(flex) - BUILTIN_HAND_MEAN["left"]
    f = SK.forward(x)
    tip, base = f.joint("left_index_tip")[0], f.joint("left_index1")[0]
    assert tip[1] < base[1] - 0.02  # palm faces -y at rest: the tip goes down
