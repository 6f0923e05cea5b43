"""ASL fingerspelling A-Z: real MediaPipe hand landmarks -> 45-D SMPL-X hand poses.

Source: the ``spoken-to-signed`` wheel's fingerspelling lexicon
(``assets/fingerspelling_lexicon/index.csv`` + ``ase/*.pose``, one short clip per letter,
read with ``pose-format``). The signer spells with the right hand (``RIGHT_HAND_LANDMARKS``,
21 MediaPipe points: wrist, then thumb CMC/MCP/IP/tip, index MCP/PIP/DIP/tip, middle, ring,
pinky), which matches :func:`motion.fk.hand_keypoint_names` point for point.

The files store x, y in pixels but the MediaPipe depth ``z`` as ``width/2 + z_normalised``
(the relative depth was not multiplied by the image width), so depth is restored as
``(z - z_wrist) * width`` before fitting (:data:`DEPTH_SCALE`, the fit error with and without
it is in the closing report of issue 3).

Fit: for one representative frame per letter (the stillest frame of the middle half) the
built-in skeleton's right hand is posed by 23 anatomical parameters (15 joint flexions,
5 finger spreads, and a free 3-D rotation of ``thumb1``; :func:`motion.hand.hand_pose`) and
compared with the landmarks after an optimal similarity alignment (Umeyama: scale, rotation,
translation) of the landmarks onto the skeleton hand, in the skeleton's wrist frame. The
parameters minimise the aligned squared distance (scipy ``least_squares``, bounded to
anatomical ranges, a 1 mm/rad prior toward the flat hand for the unobservable directions).
The reported error is the RMS distance of the 21 aligned points [mm] at skeleton scale.
"""

from __future__ import annotations

import csv
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.fingerspelling import (
    LETTERS,
    SHIPPED_ALPHABET,
    FingerspellingAlphabet,
)
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_core.motion.hand import FINGER_JOINTS, hand_pose, to_mean_relative
from robostar_data.errors import FingerspellingError

DEPTH_SCALE = "width"  # multiply (z - z_wrist) by the image width; see the module docstring
_N_PARAMS = 23
_LOWER = np.r_[np.full(15, -0.35), np.full(5, -0.35), np.full(3, -1.6)]
_UPPER = np.r_[np.full(15, 1.9), np.full(5, 0.7), np.full(3, 1.6)]
_PRIOR = 1e-3  # [m/rad] weight of the prior toward the flat hand


def default_lexicon_dir() -> Path:
    """Folder of the ``spoken-to-signed`` fingerspelling lexicon (holds ``index.csv``)."""
    try:
        import spoken_to_signed
    except ImportError as exc:
        raise FingerspellingError(
            f"the spoken-to-signed package is not installed ({exc})"
        ) from None
    return Path(spoken_to_signed.__file__).parent / "assets" / "fingerspelling_lexicon"


def _read_pose_hand(path: Path, *, depth_scale: str = DEPTH_SCALE) -> np.ndarray:
    """(F, 21, 3) right-hand landmarks of a ``.pose`` file [px], frames with full confidence."""
    try:
        from pose_format import Pose
    except ImportError as exc:
        raise FingerspellingError(f"pose-format is not installed ({exc})") from None
    try:
        pose = Pose.read(path.read_bytes())
    except Exception as exc:  # pose-format raises assorted errors on bad files
        raise FingerspellingError(f"cannot read pose file {path}: {exc}") from None
    offset = 0
    span = None
    for comp in pose.header.components:
        if comp.name == "RIGHT_HAND_LANDMARKS":
            span = (offset, offset + len(comp.points))
        offset += len(comp.points)
    if span is None or span[1] - span[0] != 21:
        raise FingerspellingError(f"{path} has no 21-point RIGHT_HAND_LANDMARKS component")
    data = np.asarray(pose.body.data[:, 0, span[0] : span[1]], dtype=np.float64)
    conf = np.asarray(pose.body.confidence[:, 0, span[0] : span[1]], dtype=np.float64)
    keep = (conf > 0.5).all(axis=1) & np.isfinite(data).all(axis=(1, 2))
    if not keep.any():
        raise FingerspellingError(f"{path}: no frame with a fully detected right hand")
    data = data[keep].copy()
    if depth_scale == "width":
        data[..., 2] = (data[..., 2] - data[:, :1, 2]) * float(pose.header.dimensions.width)
    elif depth_scale != "none":
        raise FingerspellingError(f"depth_scale must be 'width' or 'none', got {depth_scale!r}")
    return data


def load_letter_landmarks(
    lexicon_dir: str | Path | None = None, *, language: str = "ase", depth_scale: str = DEPTH_SCALE
) -> dict[str, np.ndarray]:
    """Letter -> (F, 21, 3) right-hand landmark frames [px] for A-Z of ``language``."""
    root = Path(lexicon_dir) if lexicon_dir is not None else default_lexicon_dir()
    index = root / "index.csv"
    if not index.exists():
        raise FingerspellingError(f"fingerspelling index not found: {index}")
    out: dict[str, np.ndarray] = {}
    with index.open(newline="") as f:
        for row in csv.DictReader(f):
            letter = row.get("words", "").strip().upper()
            if row.get("signed_language") != language or letter not in LETTERS or letter in out:
                continue
            out[letter] = _read_pose_hand(root / row["path"], depth_scale=depth_scale)
    missing = [c for c in LETTERS if c not in out]
    if missing:
        raise FingerspellingError(f"{index}: no {language} entries for letters {missing}")
    return out


def representative_frame(frames: np.ndarray) -> np.ndarray:
    """(21, 3) the stillest frame of the middle half of (F, 21, 3) landmark frames."""
    F = frames.shape[0]
    if F < 3:
        return frames[F // 2]
    rel = frames - frames[:, :1]
    speed = np.r_[np.inf, np.linalg.norm(np.diff(rel, axis=0), axis=-1).sum(-1)]
    lo, hi = F // 4, max(F // 4 + 1, (3 * F) // 4)
    i = lo + int(np.argmin(speed[lo:hi]))
    return frames[i]


def umeyama(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Similarity ``(s, R, t)`` minimising ``sum |s R src_i + t - dst_i|^2`` (N, 3 points)."""
    mu_s, mu_d = src.mean(0), dst.mean(0)
    a, b = src - mu_s, dst - mu_d
    cov = b.T @ a / len(src)
    U, S, Vt = np.linalg.svd(cov)
    D = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        D[2, 2] = -1
    R = U @ D @ Vt
    var = (a**2).sum() / len(src)
    s = float(np.trace(np.diag(S) @ D) / var) if var > 0 else 1.0
    return s, R, mu_d - s * R @ mu_s


@dataclass
class HandFit:
    """Result of fitting the skeleton hand to 21 landmarks.

    Attributes:
        pose: (45,) right-hand pose in the 133-D convention (relative to the built-in mean).
        params: (23,) anatomical parameters (15 flexions, 5 spreads, thumb1 rotation) [rad].
        rmse_mm: RMS distance of the 21 aligned points [mm] at skeleton scale.
        max_mm: largest single-point distance [mm].
    """

    pose: np.ndarray
    params: np.ndarray
    rmse_mm: float
    max_mm: float


class _HandModel:
    """Right-hand keypoints (21, 3) in the wrist frame as a function of the 23 parameters."""

    def __init__(self) -> None:
        self.sk = BuiltinSkeleton(hand_mean=False)  # poses are flat-relative here

    def flat_pose(self, params: np.ndarray) -> np.ndarray:  # (B, 23) -> (B, 45)
        pose = hand_pose(params[:, :15], abduction=params[:, 15:20], side="right")
        t1 = FINGER_JOINTS["thumb"][0]
        pose[:, 3 * t1 : 3 * t1 + 3] += params[:, 20:23]
        return pose

    def keypoints(self, params: np.ndarray) -> np.ndarray:  # (B, 23) -> (B, 21, 3)
        x = np.zeros((params.shape[0], layout.DIM), np.float32)
        x[:, layout.RIGHT_HAND] = self.flat_pose(params)
        kp = self.sk.forward(x).hand_keypoints("right")
        return kp - kp[:, :1]


@functools.cache
def _model() -> _HandModel:
    return _HandModel()


def fit_hand_pose(landmarks: np.ndarray) -> HandFit:
    """Fit the built-in right hand to (21, 3) landmarks (any unit and frame) -> :class:`HandFit`."""
    from scipy.optimize import least_squares

    q = np.asarray(landmarks, dtype=np.float64)
    if q.shape != (21, 3) or not np.isfinite(q).all():
        raise FingerspellingError(f"landmarks must be finite (21, 3), got {q.shape}")
    model = _model()

    def residual_batch(P: np.ndarray) -> np.ndarray:  # (B, 23) -> (B, 63 + 23)
        kp = model.keypoints(P)
        out = np.empty((P.shape[0], 63 + _N_PARAMS))
        for b in range(P.shape[0]):
            s, R, t = umeyama(q, kp[b])
            out[b, :63] = ((s * q @ R.T + t) - kp[b]).ravel()
        out[:, 63:] = _PRIOR * P
        return out

    def fun(p: np.ndarray) -> np.ndarray:
        return residual_batch(p[None])[0]

    def jac(p: np.ndarray) -> np.ndarray:
        h = 1e-5
        P = np.repeat(p[None], _N_PARAMS + 1, axis=0)
        P[1:] += h * np.eye(_N_PARAMS)
        r = residual_batch(P)
        return ((r[1:] - r[0]) / h).T

    best = None
    for init_flex in (0.2, 0.9):  # open and closed starts: the fit is non-convex
        p0 = np.zeros(_N_PARAMS)
        p0[:15] = init_flex
        sol = least_squares(fun, p0, jac=jac, bounds=(_LOWER, _UPPER), method="trf", max_nfev=200)
        if best is None or sol.cost < best.cost:
            best = sol
    p = best.x
    err = np.linalg.norm(fun(p)[:63].reshape(21, 3), axis=-1)
    flat = model.flat_pose(p[None])[0]
    return HandFit(
        pose=to_mean_relative(flat, "right").astype(np.float32),
        params=p,
        rmse_mm=float(np.sqrt((err**2).mean()) * 1000),
        max_mm=float(err.max() * 1000),
    )


def fit_alphabet(
    lexicon_dir: str | Path | None = None, *, depth_scale: str = DEPTH_SCALE, progress: bool = False
) -> FingerspellingAlphabet:
    """Fit all 26 letters (a few seconds) -> :class:`FingerspellingAlphabet`."""
    frames = load_letter_landmarks(lexicon_dir, depth_scale=depth_scale)
    items = LETTERS
    if progress:
        from tqdm import tqdm

        items = tqdm(LETTERS, desc="fit fingerspelling")
    fits = {c: fit_hand_pose(representative_frame(frames[c])) for c in items}
    return FingerspellingAlphabet(
        poses={c: f.pose for c, f in fits.items()},
        rmse_mm={c: f.rmse_mm for c, f in fits.items()},
        max_mm={c: f.max_mm for c, f in fits.items()},
    )


@functools.cache
def default_alphabet() -> FingerspellingAlphabet:
    """The A-Z alphabet: the shipped fit (``robostar_core/assets/fingerspelling_ase.npz``) if
    present, else fitted from the installed lexicon."""
    if SHIPPED_ALPHABET.exists():
        return FingerspellingAlphabet.load(SHIPPED_ALPHABET)
    return fit_alphabet()
