import numpy as np
import pytest

from robostar_core.motion.rotation import axis_angle_to_matrix
from robostar_data import FingerspellingError
from robostar_data.synth import alphabet_fit as fs


def test_alphabet_covers_a_to_z_and_fits_well():
    alphabet = fs.default_alphabet()
    assert sorted(alphabet.poses) == list(fs.LETTERS)
    assert all(p.shape == (45,) and np.isfinite(p).all() for p in alphabet.poses.values())
    assert alphabet.mean_rmse_mm < 12.0
    assert max(alphabet.rmse_mm.values()) < 20.0
    # letters are different hand poses
    P = np.stack([alphabet.poses[c] for c in fs.LETTERS])
    d = np.abs(P[:, None] - P[None]).max(-1)
    np.fill_diagonal(d, np.inf)
    assert d.min() > 0.05


def test_shipped_alphabet_matches_a_fresh_fit():
    frames = fs.load_letter_landmarks()
    shipped = fs.FingerspellingAlphabet.load(fs.SHIPPED_ALPHABET)
    for letter in ("B", "V"):
        fit = fs.fit_hand_pose(fs.representative_frame(frames[letter]))
        assert fit.rmse_mm == pytest.approx(shipped.rmse_mm[letter], abs=0.05)
        # The fit is an iterative least-squares solve in a shallow valley: on another CPU / BLAS
        # it stops a few mrad away (2.2e-3 rad seen) at the same error, so compare to 0.6 deg.
        np.testing.assert_allclose(fit.pose, shipped.poses[letter], atol=1e-2)


def test_fit_recovers_a_known_hand_under_similarity_transform():
    model = fs._model()
    rng = np.random.default_rng(0)
    params = np.zeros(23)
    params[:15] = rng.uniform(0.0, 1.2, 15)
    target = model.keypoints(params[None])[0]
    R = axis_angle_to_matrix(np.array([0.3, -1.0, 0.5]))
    landmarks = 250.0 * target @ R.T + np.array([10.0, -3.0, 7.0])  # pixels, rotated, moved
    fit = fs.fit_hand_pose(landmarks)
    assert fit.rmse_mm < 1.0


def test_fit_beats_flat_hand_and_wrong_chirality():
    frames = fs.load_letter_landmarks()
    q = fs.representative_frame(frames["A"])
    model = fs._model()
    flat = model.keypoints(np.zeros((1, 23)))[0]
    s, R, t = fs.umeyama(q, flat)
    flat_rmse = np.sqrt((np.linalg.norm(s * q @ R.T + t - flat, axis=1) ** 2).mean()) * 1000
    fit = fs.fit_hand_pose(q)
    assert fit.rmse_mm < 0.5 * flat_rmse
    assert fs.fit_hand_pose(q * np.array([-1.0, 1.0, 1.0])).rmse_mm > fit.rmse_mm


def test_umeyama_exact_similarity():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(10, 3))
    R = axis_angle_to_matrix(np.array([0.1, 0.7, -0.2]))
    dst = 2.5 * src @ R.T + 1.0
    s, R2, _ = fs.umeyama(src, dst)
    assert s == pytest.approx(2.5)
    np.testing.assert_allclose(R2, R, atol=1e-10)


def test_bad_inputs(tmp_path):
    with pytest.raises(FingerspellingError, match=r"\(21, 3\)"):
        fs.fit_hand_pose(np.zeros((20, 3)))
    with pytest.raises(FingerspellingError, match=r"index\.csv"):
        fs.load_letter_landmarks(tmp_path)
    (tmp_path / "index.csv").write_text(
        "path,spoken_language,signed_language,start,end,words,glosses,priority\n"
        "ase/a.pose,en,ase,0,1,A,A,0\n"
    )
    (tmp_path / "ase").mkdir()
    (tmp_path / "ase" / "a.pose").write_bytes(b"\x00garbage")
    with pytest.raises(FingerspellingError, match=r"a\.pose"):
        fs.load_letter_landmarks(tmp_path)
