"""Batched similarity Procrustes (Umeyama) for every pair of frames.

The optimal rotation is found with Horn's quaternion method: the rotation that maps the
centred source points onto the centred target points is the unit quaternion of the largest
eigenvalue of a 4x4 symmetric "key" matrix built from their cross-covariance. That largest
eigenvalue equals ``trace(D S)`` of Umeyama's SVD solution (reflections are excluded by
construction), so it also gives the optimal uniform scale. The eigenvalue is found by Newton
iterations on the characteristic quartic from a guaranteed upper bound (monotone
convergence; 5-6 iterations on motion data) and the eigenvector from column 0 of the
adjugate of ``N - lambda I``. Everything is elementwise numpy over blocks of frame pairs
(structure of arrays, sized to stay in cache); on this CPU that was ~5-10x faster than one
LAPACK SVD per 3x3 matrix. Pairs where column 0 is ill-conditioned (rotations near 180 deg,
or a repeated eigenvalue from degenerate, e.g. collinear, point sets) fall back to
``numpy.linalg.eigh``; tests compare every case against the SVD solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robostar_eval.exceptions import InvalidInputError

__all__ = ["SimilarityTransform", "fit_similarity", "pairwise_pa_errors"]

_NEWTON_ITERS = 60
_FALLBACK_REL = 1e-9  # adjugate column norm below this (relative to bound^3): use eigh
_BLOCK_PAIRS = 4096  # frame pairs solved per vectorised block
_MIN_Q0 = 0.1  # |q0| below this (rotation angle above ~169 deg): use eigh


@dataclass(frozen=True)
class SimilarityTransform:
    """Batch of similarity transforms ``A(z) = s z R^T + t`` (paper A.5).

    Attributes:
        scale: (...,) uniform scale s (>= 0).
        rotation: (..., 3, 3) proper rotations R (det +1).
        translation: (..., 3) translation t [m].
    """

    scale: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Transform points (..., K, 3) [m] -> (..., K, 3) [m]."""
        rotated = np.einsum("...ab,...kb->...ka", self.rotation, points)
        return self.scale[..., None, None] * rotated + self.translation[..., None, :]


def _optimal_rotation(
    m: np.ndarray, sq_src: np.ndarray, sq_dst: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Rotation maximising sum_k y_k . R x_k, and that maximum (= Umeyama's trace(DS)).

    Args:
        m: (9, P) cross-covariances M[a, b] = sum_k x_ka y_kb of centred source points x and
            target points y, row-major entries as rows (structure of arrays over P pairs).
        sq_src, sq_dst: (P,) sums of squared norms of the centred point sets.

    Returns:
        R (P, 3, 3) and lambda_max (P,).
    """
    Sxx, Sxy, Sxz, Syx, Syy, Syz, Szx, Szy, Szz = m
    # Horn's symmetric, trace-free key matrix N (upper triangle).
    n00 = Sxx + Syy + Szz
    n01 = Syz - Szy
    n02 = Szx - Sxz
    n03 = Sxy - Syx
    n11 = Sxx - Syy - Szz
    n12 = Sxy + Syx
    n13 = Szx + Sxz
    n22 = -Sxx + Syy - Szz
    n23 = Syz + Szy
    n33 = -Sxx - Syy + Szz
    n = [[n00, n01, n02, n03], [n01, n11, n12, n13], [n02, n12, n22, n23], [n03, n13, n23, n33]]
    # Characteristic polynomial l^4 + c2 l^2 + c1 l + c0 of the trace-free N, using
    # tr(N^2) = 4 |M|_F^2 and tr(N^3) = 24 det(M) (Newton's identities).
    frob2 = (m * m).sum(axis=0)
    det_m = (
        Sxx * (Syy * Szz - Syz * Szy)
        - Sxy * (Syx * Szz - Syz * Szx)
        + Sxz * (Syx * Szy - Syy * Szx)
    )
    c2 = -2.0 * frob2
    c1 = -8.0 * det_m
    c0 = _det4(n)
    # lambda_max <= min(sqrt(|x|^2 |y|^2), sqrt(3)|M|_F): Newton from above is monotone.
    bound = np.sqrt(sq_src * sq_dst)
    nuclear_bound = np.sqrt(3.0 * frob2)  # sum of singular values <= this
    eps = float(np.finfo(m.dtype).eps)
    tiny = float(np.finfo(m.dtype).tiny)
    lam = np.minimum(bound, nuclear_bound) * (1.0 + 8 * eps) + tiny
    for _ in range(_NEWTON_ITERS):
        lam2 = lam * lam
        p = (lam2 + c2) * lam2 + c1 * lam + c0
        dp = (4.0 * lam2 + 2.0 * c2) * lam + c1
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(dp > 0, p / dp, 0.0)
        lam -= step
        if np.all(np.abs(step) <= 400 * eps * lam):
            break
    # Eigenvector: column 0 of adj(N - lam I) = c q0 q (rank one for a simple eigenvalue).
    # It is well conditioned unless q0 ~ 0 (rotations near 180 deg) or lam is repeated
    # (degenerate point sets); those pairs fall back to eigh.
    a = [[n[i][j] - lam if i == j else n[i][j] for j in range(4)] for i in range(4)]
    q = _adjugate_column0(a)  # (4, P)
    qn = np.sqrt((q * q).sum(axis=0))
    scale3 = np.maximum(bound, tiny) ** 3
    bad = ~np.isfinite(qn) | (qn <= _FALLBACK_REL * scale3)
    bad |= np.abs(q[0]) < _MIN_Q0 * qn
    q = q / np.where(qn > 0, qn, 1.0)
    if np.any(bad):
        N_bad = np.stack([np.stack([n[i][j][bad] for j in range(4)], -1) for i in range(4)], -2)
        w, v = np.linalg.eigh(N_bad)
        q[:, bad] = v[..., -1].T
        lam[bad] = w[..., -1]
    return _quaternion_to_rotation(q), np.maximum(lam, 0.0)


def _det2(a: list[list[np.ndarray]], r: tuple[int, int], c: tuple[int, int]) -> np.ndarray:
    return a[r[0]][c[0]] * a[r[1]][c[1]] - a[r[0]][c[1]] * a[r[1]][c[0]]


def _det4(a: list[list[np.ndarray]]) -> np.ndarray:
    """Determinant of a 4x4 matrix of arrays (Laplace over the 2x2 minors of rows 0-1)."""
    pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    total = 0.0
    for c in pairs:
        comp = tuple(k for k in range(4) if k not in c)
        sign = (-1.0) ** (0 + 1 + c[0] + c[1])
        total = total + sign * _det2(a, (0, 1), c) * _det2(a, (2, 3), comp)
    return total


def _det3(a: list[list[np.ndarray]]) -> np.ndarray:
    return (
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    )


def _adjugate_column0(a: list[list[np.ndarray]]) -> np.ndarray:
    """Column 0 of the adjugate of a symmetric 4x4 matrix of arrays -> (4, P)."""
    out = []
    for i in range(4):
        rows = [r for r in range(4) if r != 0]
        cols = [c for c in range(4) if c != i]
        cof = _det3([[a[r][c] for c in cols] for r in rows])
        out.append(-cof if i % 2 else cof)
    return np.stack(out)


def _quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (4, P) as (w, x, y, z) -> rotation matrices (P, 3, 3)."""
    w, x, y, z = q
    R = np.empty((q.shape[1], 3, 3), dtype=q.dtype)
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - w * z)
    R[:, 0, 2] = 2 * (x * z + w * y)
    R[:, 1, 0] = 2 * (x * y + w * z)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - w * x)
    R[:, 2, 0] = 2 * (x * z - w * y)
    R[:, 2, 1] = 2 * (y * z + w * x)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def fit_similarity(src: np.ndarray, dst: np.ndarray) -> SimilarityTransform:
    """Least-squares similarity transform mapping ``src`` onto ``dst`` (Umeyama 1991).

    Minimises sum_k ||s R src_k + t - dst_k||^2 over s >= 0, proper rotations R and t.

    Args:
        src: (..., K, 3) source points [m] (the prediction).
        dst: (..., K, 3) target points [m] (the reference), same K, broadcastable batch.

    Returns:
        The batch of transforms; a degenerate source (all points equal) gets scale 0.
    """
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    if src.shape[-1] != 3 or dst.shape[-1] != 3 or src.shape[-2] != dst.shape[-2]:
        raise InvalidInputError(
            f"point sets must be (..., K, 3) with equal K, got {src.shape} and {dst.shape}"
        )
    mu_s = src.mean(axis=-2)
    mu_d = dst.mean(axis=-2)
    X = src - mu_s[..., None, :]
    Y = dst - mu_d[..., None, :]
    M = np.einsum("...ka,...kb->...ab", X, Y)
    batch = M.shape[:-2]
    sq_x = np.broadcast_to(np.einsum("...ka,...ka->...", X, X), batch)
    sq_y = np.broadcast_to(np.einsum("...ka,...ka->...", Y, Y), batch)
    R, lam = _optimal_rotation(np.ascontiguousarray(M.reshape(-1, 9).T), sq_x.ravel(), sq_y.ravel())
    R, lam = R.reshape(*batch, 3, 3), lam.reshape(batch)
    scale = np.where(sq_x > 0, lam / np.where(sq_x > 0, sq_x, 1.0), 0.0)
    t = mu_d - scale[..., None] * np.einsum("...ab,...b->...a", R, mu_s)
    return SimilarityTransform(scale=scale, rotation=R, translation=t)


def pairwise_pa_errors(
    pred_fit: np.ndarray,
    gt_fit: np.ndarray,
    pred_score: np.ndarray | None = None,
    gt_score: np.ndarray | None = None,
    *,
    dtype: type = np.float64,
) -> np.ndarray:
    """Per-frame-pair PA cost c_PA(i, j) of paper A.5 for all pairs at once.

    For every pair (i, j) a similarity transform is fitted from prediction frame i to
    reference frame j on the fit points, applied to the prediction's score points, and the
    mean Euclidean error over the score points is returned.

    Args:
        pred_fit: (N, Kf, 3) prediction points used for the fit [m].
        gt_fit: (M, Kf, 3) reference points used for the fit [m].
        pred_score: (N, Ks, 3) prediction points scored (default: the fit points).
        gt_score: (M, Ks, 3) reference points scored (default: the fit points).
        dtype: working precision of the per-pair solver and the error evaluation
            (centring and the returned costs are float64). ``np.float32`` is ~2x faster;
            its cost error is ~1e-7 relative.

    Returns:
        (N, M) cost matrix [m].
    """
    pred_fit = np.asarray(pred_fit, dtype=np.float64)
    gt_fit = np.asarray(gt_fit, dtype=np.float64)
    pred_score = pred_fit if pred_score is None else np.asarray(pred_score, dtype=np.float64)
    gt_score = gt_fit if gt_score is None else np.asarray(gt_score, dtype=np.float64)
    for name, arr in (("pred_fit", pred_fit), ("gt_fit", gt_fit)):
        if arr.ndim != 3 or arr.shape[-1] != 3 or arr.shape[0] == 0:
            raise InvalidInputError(f"{name} must be (T>0, K, 3), got {arr.shape}")
    N, Kf = pred_fit.shape[:2]
    M = gt_fit.shape[0]
    Ks = pred_score.shape[1]
    if gt_fit.shape[1] != Kf or pred_score.shape != (N, Ks, 3) or gt_score.shape != (M, Ks, 3):
        raise InvalidInputError(
            f"inconsistent point sets: pred_fit {pred_fit.shape}, gt_fit {gt_fit.shape}, "
            f"pred_score {pred_score.shape}, gt_score {gt_score.shape}"
        )
    mu_p = pred_fit.mean(axis=1)  # (N, 3)
    mu_g = gt_fit.mean(axis=1)  # (M, 3)
    X = pred_fit - mu_p[:, None]  # (N, Kf, 3)
    Y = gt_fit - mu_g[:, None]  # (M, Kf, 3)
    Xa = np.ascontiguousarray(X.transpose(2, 0, 1), dtype=dtype)  # (3, N, Kf)
    Ya = np.ascontiguousarray(Y.transpose(2, 1, 0), dtype=dtype)  # (3, Kf, M)
    sq_x = np.einsum("nka,nka->n", X, X).astype(dtype)  # (N,)
    sq_y = np.einsum("mka,mka->m", Y, Y).astype(dtype)  # (M,)
    Xs = np.ascontiguousarray((pred_score - mu_p[:, None]).transpose(0, 2, 1), dtype=dtype)
    Ys = np.ascontiguousarray((gt_score - mu_g[:, None]).transpose(0, 2, 1), dtype=dtype)
    out = np.empty((N, M))
    # Blocks of prediction rows keep the ~50 temporaries of the solver in cache.
    rows = max(1, _BLOCK_PAIRS // M)
    for i0 in range(0, N, rows):
        i1 = min(N, i0 + rows)
        n = i1 - i0
        # Cross-covariances, entry by entry: M_ij[a, b] = X_i[:, a] . Y_j[:, b].
        m = np.empty((9, n, M), dtype=dtype)
        for a in range(3):
            for b in range(3):
                np.matmul(Xa[a, i0:i1], Ya[b], out=m[3 * a + b])
        sx = np.repeat(sq_x[i0:i1], M)  # (n*M,) pair (i, j) -> i
        sy = np.tile(sq_y, n)
        R, lam = _optimal_rotation(m.reshape(9, n * M), sx, sy)
        scale = np.where(sx > 0, lam / np.where(sx > 0, sx, 1.0), 0.0)  # (n*M,)
        sR = (scale[:, None, None] * R).reshape(n, M * 3, 3)  # rows (j, a)
        moved = np.matmul(sR, Xs[i0:i1]).reshape(n, M, 3, Ks)  # s R x_ik for every j
        diff = moved - Ys[None]
        diff *= diff
        dist = np.sqrt(diff[:, :, 0] + diff[:, :, 1] + diff[:, :, 2])  # (n, M, Ks)
        out[i0:i1] = dist.mean(axis=-1)
    return out
