import numpy as np

from robostar_core.motion.rotation import (
    axis_angle_to_matrix,
    axis_angle_to_quat,
    matrix_to_axis_angle,
    quat_multiply,
    quat_slerp,
    quat_to_axis_angle,
)


def _random_aa(n, seed=0, max_angle=np.pi - 1e-3):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return axis * rng.uniform(0, max_angle, size=(n, 1))


def test_rodrigues_hand_computed_case():
    R = axis_angle_to_matrix(np.array([0.0, 0.0, np.pi / 2]))
    np.testing.assert_allclose(R @ [1.0, 0, 0], [0, 1.0, 0], atol=1e-12)  # x -> y about z


def test_matrices_are_rotations():
    R = axis_angle_to_matrix(_random_aa(500))
    np.testing.assert_allclose(
        R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_axis_angle_round_trips():
    aa = _random_aa(1000, seed=1)
    np.testing.assert_allclose(matrix_to_axis_angle(axis_angle_to_matrix(aa)), aa, atol=1e-7)
    np.testing.assert_allclose(quat_to_axis_angle(axis_angle_to_quat(aa)), aa, atol=1e-9)


def test_small_angles_are_exact_to_first_order():
    aa = np.array([[1e-10, -2e-10, 3e-10], [0.0, 0.0, 0.0]])
    R = axis_angle_to_matrix(aa)
    np.testing.assert_allclose(R[1], np.eye(3))
    np.testing.assert_allclose(matrix_to_axis_angle(R), aa, atol=1e-15)


def test_quaternion_product_matches_matrix_product():
    a, b = _random_aa(50, 2), _random_aa(50, 3)
    q = quat_multiply(axis_angle_to_quat(a), axis_angle_to_quat(b))
    R = axis_angle_to_matrix(a) @ axis_angle_to_matrix(b)
    np.testing.assert_allclose(axis_angle_to_matrix(quat_to_axis_angle(q)), R, atol=1e-9)


def test_slerp_midpoint_about_fixed_axis():
    q0 = axis_angle_to_quat(np.array([0.0, 0.0, 0.2]))
    q1 = axis_angle_to_quat(np.array([0.0, 0.0, 1.0]))
    q = quat_slerp(q0, q1, np.array(0.5))
    np.testing.assert_allclose(quat_to_axis_angle(q), [0, 0, 0.6], atol=1e-12)
