"""DTW-JPE and DTW-PA-JPE (paper appendix A.5), on joint arrays or on motions.

For each part p in {body, left hand, right hand} a (N, M) cost matrix between every
prediction frame i and reference frame j is built, and the score is the accumulated cost
along the optimal monotonic DTW path [m] (not length-normalised):

* JPE: body points translation-aligned at the root (pelvis), each hand at its wrist
  (keypoint 0); cost = mean Euclidean distance over the part's K_p points.
* PA-JPE: a similarity transform (scale, rotation, translation; Umeyama) fitted per frame
  pair, for the body on all skeleton points (``FKResult.positions``: the 55 SMPL-X joints
  and the 15 landmarks of the FK backend) and scored on the 12 metric joints, for each hand
  fitted and scored on its 21 keypoints. The per-pair solver runs in float32 by default
  (costs change by ~1e-6 relative against float64).

Sequences keep their native lengths (N and M may differ). The hand score is the mean of the
two hands, and the reported numbers are means over the test set.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm.auto import tqdm

from robostar_core.motion.fk import BuiltinSkeleton, FKResult, Skeleton
from robostar_eval.dtw import dtw_costs
from robostar_eval.exceptions import InvalidInputError, MismatchError
from robostar_eval.procrustes import pairwise_pa_errors

__all__ = [
    "GeometryScores",
    "MetricJoints",
    "geometry_scores",
    "jpe_cost_matrix",
    "pa_cost_matrix",
    "sequence_costs",
]

K_BODY = 12
K_HAND = 21
PART_KEYS = ("body", "left_hand", "right_hand")


def _check_points(name: str, x: np.ndarray, k: int | None) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 3 or x.shape[-1] != 3 or x.shape[0] == 0 or (k is not None and x.shape[1] != k):
        want = f"(T>0, {k if k is not None else 'K'}, 3)"
        raise InvalidInputError(f"{name} must have shape {want}, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InvalidInputError(f"{name} holds NaN or inf values")
    return x


@dataclass(frozen=True)
class MetricJoints:
    """The points one sequence is scored on, all in metres, in one body frame.

    Attributes:
        body: (T, 12, 3) metric body joints (neck, L/R shoulder, elbow, wrist, ear, eye, nose).
        root: (T, 3) the SMPL-X root (pelvis) the body is translation-aligned at for JPE.
        body_fit: (T, J, 3) all available skeleton points, used to fit the body PA transform.
        left_hand, right_hand: (T, 21, 3) hand keypoints, wrist first.
    """

    body: np.ndarray
    root: np.ndarray
    body_fit: np.ndarray
    left_hand: np.ndarray
    right_hand: np.ndarray

    def __post_init__(self) -> None:
        body = _check_points("body", self.body, K_BODY)
        T = body.shape[0]
        root = np.asarray(self.root, dtype=np.float64)
        if root.shape != (T, 3) or not np.all(np.isfinite(root)):
            raise InvalidInputError(f"root must be finite with shape ({T}, 3), got {root.shape}")
        fit = _check_points("body_fit", self.body_fit, None)
        lh = _check_points("left_hand", self.left_hand, K_HAND)
        rh = _check_points("right_hand", self.right_hand, K_HAND)
        for name, arr in (("body_fit", fit), ("left_hand", lh), ("right_hand", rh)):
            if arr.shape[0] != T:
                raise InvalidInputError(f"{name} has {arr.shape[0]} frames, body has {T}")
        for name, arr in (("body", body), ("root", root), ("body_fit", fit)):
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "left_hand", lh)
        object.__setattr__(self, "right_hand", rh)

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return self.body.shape[0]

    @classmethod
    def from_fk(cls, fk: FKResult) -> MetricJoints:
        """Take the metric points of an FK result (root = the ``pelvis`` joint)."""
        return cls(
            body=fk.metric_body(),
            root=fk.joint("pelvis"),
            body_fit=fk.positions,
            left_hand=fk.hand_keypoints("left"),
            right_hand=fk.hand_keypoints("right"),
        )

    @classmethod
    def from_motion(cls, data: np.ndarray, skeleton: Skeleton | None = None) -> MetricJoints:
        """FK of a (T, 133) motion array (default: :class:`BuiltinSkeleton`)."""
        return cls.from_fk((skeleton or BuiltinSkeleton()).forward(data))


def jpe_cost_matrix(
    pred: np.ndarray, gt: np.ndarray, *, pred_anchor: np.ndarray, gt_anchor: np.ndarray
) -> np.ndarray:
    """c_JPE(i, j): mean distance after translating prediction frame i onto the reference.

    Args:
        pred: (N, K, 3) prediction points [m]; gt: (M, K, 3) reference points [m].
        pred_anchor: (N, 3) and gt_anchor: (M, 3) the alignment points (root or wrist).

    Returns:
        (N, M) cost [m]. Squared distances are expanded as |p|^2 + |g|^2 - 2 p.g with the
        cross term as one batched matmul (float64: ~1e-8 m error per cell).
    """
    pred = _check_points("pred", pred, None)
    gt = _check_points("gt", gt, pred.shape[1])
    pk = np.ascontiguousarray((pred - pred_anchor[:, None]).transpose(1, 0, 2))  # (K, N, 3)
    gk = np.ascontiguousarray((gt - gt_anchor[:, None]).transpose(1, 2, 0))  # (K, 3, M)
    sq = np.matmul(pk, gk)  # (K, N, M)
    sq *= -2.0
    sq += np.einsum("knc,knc->kn", pk, pk)[:, :, None]
    sq += np.einsum("kcm,kcm->km", gk, gk)[:, None, :]
    np.maximum(sq, 0.0, out=sq)
    np.sqrt(sq, out=sq)
    return sq.mean(axis=0)


def pa_cost_matrix(
    pred_fit: np.ndarray,
    gt_fit: np.ndarray,
    pred_score: np.ndarray | None = None,
    gt_score: np.ndarray | None = None,
    *,
    dtype: type = np.float32,
) -> np.ndarray:
    """c_PA(i, j) for all frame pairs [m]; see :func:`procrustes.pairwise_pa_errors`.

    The default float32 working precision changes the costs by ~1e-6 relative (measured
    against float64 on FK motion) at half the time.
    """
    return pairwise_pa_errors(pred_fit, gt_fit, pred_score, gt_score, dtype=dtype)


def sequence_costs(
    pred: MetricJoints, gt: MetricJoints, *, timings: dict[str, float] | None = None
) -> dict[str, np.ndarray]:
    """All six (N, M) cost matrices of one prediction/reference pair [m].

    Keys ``jpe/body``, ``jpe/left_hand``, ``jpe/right_hand``, ``pa/body``, ``pa/left_hand``,
    ``pa/right_hand``. If ``timings`` is given, the seconds spent on the JPE and on the
    Procrustes (PA) costs are added to its ``jpe_cost`` and ``pa_cost`` entries.
    """
    if pred.body_fit.shape[1] != gt.body_fit.shape[1]:
        raise MismatchError(
            f"body_fit point counts differ: {pred.body_fit.shape[1]} vs {gt.body_fit.shape[1]}"
        )
    t0 = time.perf_counter()
    out = {
        "jpe/body": jpe_cost_matrix(pred.body, gt.body, pred_anchor=pred.root, gt_anchor=gt.root)
    }
    for side in ("left_hand", "right_hand"):
        p, g = getattr(pred, side), getattr(gt, side)
        out[f"jpe/{side}"] = jpe_cost_matrix(p, g, pred_anchor=p[:, 0], gt_anchor=g[:, 0])
    t1 = time.perf_counter()
    out["pa/body"] = pa_cost_matrix(pred.body_fit, gt.body_fit, pred.body, gt.body)
    for side in ("left_hand", "right_hand"):
        out[f"pa/{side}"] = pa_cost_matrix(getattr(pred, side), getattr(gt, side))
    if timings is not None:
        timings["jpe_cost"] = timings.get("jpe_cost", 0.0) + t1 - t0
        timings["pa_cost"] = timings.get("pa_cost", 0.0) + time.perf_counter() - t1
    return out


@dataclass
class GeometryScores:
    """Per-sequence DTW scores [m] and their test-set means.

    Attributes:
        per_sequence: {key: (S,)} for the six ``jpe|pa / body|left_hand|right_hand`` keys.
        seconds: wall time [s] of the JPE costs, the Procrustes costs and the DTW sweeps.
    """

    per_sequence: dict[str, np.ndarray]
    seconds: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, float]:
        """Means over the test set: ``pa_body``, ``pa_hand``, ``jpe_body``, ``jpe_hand``.

        The hand score of a sequence is the mean of its left and right hand.
        """
        ps = self.per_sequence
        out = {}
        for m in ("pa", "jpe"):
            out[f"{m}_body"] = float(np.mean(ps[f"{m}/body"]))
            hand = 0.5 * (ps[f"{m}/left_hand"] + ps[f"{m}/right_hand"])
            out[f"{m}_hand"] = float(np.mean(hand))
        return out


_KEYS = tuple(f"{m}/{p}" for m in ("jpe", "pa") for p in PART_KEYS)


def _score_chunk(
    pairs: list[tuple[MetricJoints, MetricJoints]],
) -> tuple[np.ndarray, dict[str, float]]:
    """(len(pairs), 6) DTW scores in :data:`_KEYS` order and the seconds spent."""
    seconds = {"jpe_cost": 0.0, "pa_cost": 0.0, "dtw": 0.0}
    mats = [sequence_costs(p, g, timings=seconds) for p, g in pairs]
    t0 = time.perf_counter()
    flat = dtw_costs([m[k] for m in mats for k in _KEYS]).reshape(len(pairs), len(_KEYS))
    seconds["dtw"] += time.perf_counter() - t0
    return flat, seconds


def geometry_scores(
    preds: Sequence[MetricJoints],
    gts: Sequence[MetricJoints],
    *,
    chunk: int = 32,
    workers: int = 1,
    progress: bool = False,
) -> GeometryScores:
    """DTW-JPE and DTW-PA-JPE of every (prediction, reference) pair.

    Args:
        preds, gts: paired sequences (same count, >= 1), native lengths.
        chunk: pairs whose cost matrices are built before one batched DTW sweep.
        workers: processes scoring chunks in parallel (1 = in this process).
        progress: show a tqdm bar.

    Returns:
        Scores; ``seconds`` holds ``jpe_cost``, ``pa_cost`` and ``dtw`` times [s] (summed
        over workers).
    """
    if len(preds) != len(gts):
        raise MismatchError(f"{len(preds)} predictions but {len(gts)} references")
    if len(preds) == 0:
        raise InvalidInputError("no sequences to score")
    if workers < 1:
        raise InvalidInputError(f"workers must be >= 1, got {workers}")
    starts = list(range(0, len(preds), chunk))
    jobs = [list(zip(preds[s : s + chunk], gts[s : s + chunk], strict=True)) for s in starts]
    bar = tqdm(total=len(preds), desc="geometry", unit="seq", disable=not progress)
    results: list[tuple[np.ndarray, dict[str, float]]] = []
    if workers == 1:
        for job in jobs:
            results.append(_score_chunk(job))
            bar.update(len(job))
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers) as pool:
            for job, res in zip(jobs, pool.map(_score_chunk, jobs), strict=True):
                results.append(res)
                bar.update(len(job))
    bar.close()
    flat = np.concatenate([r[0] for r in results], axis=0)
    seconds = {k: sum(r[1][k] for r in results) for k in ("jpe_cost", "pa_cost", "dtw")}
    per = {k: flat[:, c].copy() for c, k in enumerate(_KEYS)}
    return GeometryScores(per_sequence=per, seconds=seconds)
