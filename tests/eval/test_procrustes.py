"""Batched Umeyama fit against a per-pair SVD reference."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_eval.exceptions import InvalidInputError
from robostar_eval.procrustes import fit_similarity, pairwise_pa_errors


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _umeyama_svd(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    mu_s, mu_d = src.mean(0), dst.mean(0)
    X, Y = src - mu_s, dst - mu_d
    U, D, Vt = np.linalg.svd(Y.T @ X / len(src))
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1
    R = U @ S @ Vt
    s = np.trace(np.diag(D) @ S) / (X**2).sum(1).mean()
    return s, R, mu_d - s * R @ mu_s


@pytest.mark.parametrize("case", ["random", "near_fit", "planar", "mirrored", "half_turn"])
def test_fit_matches_svd_umeyama(case: str) -> None:
    rng = np.random.default_rng(3)
    for _ in range(40):
        K = int(rng.integers(4, 25))
        src = rng.normal(size=(K, 3))
        dst = rng.normal(size=(K, 3))
        if case == "near_fit":
            dst = 1.7 * src @ _random_rotation(rng).T + 0.3 + 0.01 * rng.normal(size=(K, 3))
        elif case == "planar":
            src[:, 2] = 0.0
        elif case == "mirrored":
            dst = -src + 0.01 * rng.normal(size=(K, 3))  # best proper rotation is not a mirror
        elif case == "half_turn":
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            R_pi = 2 * np.outer(axis, axis) - np.eye(3)  # 180 deg about axis
            dst = src @ R_pi.T
        s, R, t = _umeyama_svd(src, dst)
        T = fit_similarity(src, dst)
        assert np.linalg.det(T.rotation) == pytest.approx(1.0)
        assert T.scale == pytest.approx(s, abs=1e-9)
        np.testing.assert_allclose(T.rotation, R, atol=1e-8)
        np.testing.assert_allclose(T.translation, t, atol=1e-8)


def test_pairwise_errors_equal_per_pair_fits() -> None:
    rng = np.random.default_rng(4)
    P, G = rng.normal(size=(7, 21, 3)), rng.normal(size=(5, 21, 3))
    got = pairwise_pa_errors(P, G)
    for i in range(7):
        for j in range(5):
            s, R, t = _umeyama_svd(P[i], G[j])
            want = np.linalg.norm(s * P[i] @ R.T + t - G[j], axis=1).mean()
            assert got[i, j] == pytest.approx(want, rel=1e-5)


def test_fit_and_score_sets_can_differ() -> None:
    rng = np.random.default_rng(5)
    P, G = rng.normal(size=(4, 30, 3)), rng.normal(size=(3, 30, 3))
    got = pairwise_pa_errors(P, G, P[:, :12], G[:, :12])
    s, R, t = _umeyama_svd(P[2], G[1])  # fitted on all 30 points ...
    want = np.linalg.norm(s * P[2, :12] @ R.T + t - G[1, :12], axis=1).mean()  # scored on 12
    assert got[2, 1] == pytest.approx(want, rel=1e-5)


def test_exact_similarity_gives_zero_error() -> None:
    rng = np.random.default_rng(6)
    P = rng.normal(size=(6, 21, 3))
    G = 0.4 * P @ _random_rotation(rng).T + np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(np.diag(pairwise_pa_errors(P, G)), 0.0, atol=1e-5)


def test_collapsed_source_gets_zero_scale() -> None:
    T = fit_similarity(np.ones((5, 3)), np.random.default_rng(7).normal(size=(5, 3)))
    assert T.scale == 0.0 and np.all(np.isfinite(T.rotation))


def test_mismatched_point_counts_raise() -> None:
    with pytest.raises(InvalidInputError, match="equal K"):
        fit_similarity(np.zeros((4, 3)), np.zeros((5, 3)))


def test_float32_solver_agrees_with_float64() -> None:
    rng = np.random.default_rng(8)
    base = rng.normal(size=(21, 3)) * 0.05
    P = base + np.cumsum(rng.normal(size=(40, 21, 3)) * 0.003, axis=0)
    G = base + np.cumsum(rng.normal(size=(30, 21, 3)) * 0.003, axis=0)
    e64 = pairwise_pa_errors(P, G)
    e32 = pairwise_pa_errors(P, G, dtype=np.float32)
    np.testing.assert_allclose(e32, e64, rtol=1e-4, atol=1e-7)
