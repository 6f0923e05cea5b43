import numpy as np
import pytest

from robostar_core.motion import (
    EmptyMotionError,
    InvalidFpsError,
    Motion,
    NonFiniteMotionError,
    Normalizer,
    NormalizerError,
    resample,
)
from robostar_core.motion.rotation import axis_angle_to_matrix


def test_resample_keeps_duration_and_metadata():
    m = Motion(np.zeros((60, 133)), fps=30, text="x", name="n")
    r = resample(m, 24)
    assert r.n_frames == 48 and r.fps == 24
    assert (r.text, r.name) == ("x", "n")
    assert r.duration == pytest.approx(m.duration)


def test_resample_constant_angular_velocity_is_exact():
    # a joint rotating about a fixed axis at constant speed: slerp reproduces it exactly
    T, fps = 31, 30.0
    x = np.zeros((T, 133), np.float32)
    x[:, 14 * 3 - 2] = np.linspace(0.0, 1.5, T)  # some body joint, y component
    x[:, 123:] = np.linspace(0, 1, T)[:, None]  # expression: linear
    r = resample(Motion(x, fps=fps), 60.0)
    t = np.arange(r.n_frames) / 60.0
    expected = np.clip(t * fps, 0, T - 1) * (1.5 / (T - 1))
    np.testing.assert_allclose(r.data[:, 14 * 3 - 2], expected, atol=1e-5)
    np.testing.assert_allclose(r.data[:, 123], np.clip(t * fps, 0, T - 1) / (T - 1), atol=1e-5)


def test_resample_slerp_matches_rotation_geodesic():
    rng = np.random.default_rng(0)
    x = rng.normal(0, 0.5, (2, 133)).astype(np.float32)
    r = resample(Motion(x, fps=1.0), 2.0).data  # frames at t = 0, 0.5 (midpoint), 1, 1
    R0 = axis_angle_to_matrix(x[0, :3])
    R1 = axis_angle_to_matrix(x[1, :3])
    Rm = axis_angle_to_matrix(r[1, :3])
    # midpoint of the geodesic: equal angles to both ends
    d0 = np.arccos(np.clip((np.trace(R0.T @ Rm) - 1) / 2, -1, 1))
    d1 = np.arccos(np.clip((np.trace(Rm.T @ R1) - 1) / 2, -1, 1))
    assert d0 == pytest.approx(d1, abs=1e-5)


def test_resample_bad_fps():
    with pytest.raises(InvalidFpsError):
        resample(Motion(np.zeros((3, 133))), 0)


def test_normalizer_round_trip_and_stats(tmp_path):
    rng = np.random.default_rng(0)
    arrays = [rng.normal(3.0, 2.0, (n, 133)) for n in (50, 80, 70)]
    norm = Normalizer.fit(arrays)
    z = norm.apply(np.concatenate(arrays))
    np.testing.assert_allclose(z.mean(0), 0, atol=1e-4)
    np.testing.assert_allclose(z.std(0), 1, atol=1e-4)
    np.testing.assert_allclose(norm.invert(norm.apply(arrays[0])), arrays[0], atol=1e-4)
    norm.save(tmp_path / "n.npz")
    other = Normalizer.load(tmp_path / "n.npz")
    np.testing.assert_array_equal(other.mean, norm.mean)
    np.testing.assert_array_equal(other.std, norm.std)
    assert other.eps == norm.eps


def test_normalizer_constant_dim_is_finite():
    x = np.ones((10, 4))
    norm = Normalizer.fit([x])
    assert np.all(norm.apply(x) == 0)
    assert np.isfinite(norm.apply(x + 1)).all()


def test_normalizer_bad_inputs(tmp_path):
    with pytest.raises(EmptyMotionError):
        Normalizer.fit([])
    with pytest.raises(NormalizerError, match="dim 5"):
        Normalizer.fit([np.zeros((3, 4)), np.zeros((3, 5))])
    with pytest.raises(NonFiniteMotionError, match="array 1"):
        Normalizer.fit([np.zeros((3, 4)), np.full((3, 4), np.nan)])
    norm = Normalizer.fit([np.random.default_rng(0).normal(size=(5, 4))])
    with pytest.raises(NormalizerError, match="last dimension 4"):
        norm.apply(np.zeros((2, 3)))
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(NormalizerError, match=r"bad\.npz"):
        Normalizer.load(tmp_path / "bad.npz")
