"""Text dependence: does a generated motion match *its own* sentence better than the others?

A generator that ignores its text can still score a fair DTW-JPE (every sentence starts and
ends at rest, signs share locations), so Table 1 adds two numbers computed on the same joints:

* the cost of prediction i against reference j is the length-normalised DTW-JPE of body and
  right hand, ``c(i, j) = (DTW_body(i, j) + DTW_right(i, j)) / (N_i + M_j)`` [m per frame];
* the split is cut into consecutive blocks of ``block`` sentences (20 by default; a last,
  shorter block of at least 2 is scored too); within a block every prediction is compared
  with every reference;
* **own top-1**: the share of predictions whose cheapest reference is their own sentence
  (chance ``1 / block``; the corpus renderer on the true gloss scores 1.0 on SynthSign);
* **own/other ratio**: mean over predictions of ``c(i, i)`` divided by the mean of
  ``c(i, j)`` over the other references of its block (1.0 for a text-independent model,
  lower is better).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robostar_eval.dtw import dtw_costs
from robostar_eval.exceptions import InvalidInputError, MismatchError
from robostar_eval.geometry import MetricJoints, jpe_cost_matrix

__all__ = ["TextDependence", "pairwise_costs", "text_dependence"]


def pairwise_costs(preds: Sequence[MetricJoints], refs: Sequence[MetricJoints]) -> np.ndarray:
    """(P, R) length-normalised DTW-JPE of body + right hand [m per frame] (module docstring)."""
    mats, norms = [], []
    for p in preds:
        for r in refs:
            mats.append(jpe_cost_matrix(p.body, r.body, pred_anchor=p.root, gt_anchor=r.root))
            ph, rh = p.right_hand, r.right_hand
            mats.append(jpe_cost_matrix(ph, rh, pred_anchor=ph[:, 0], gt_anchor=rh[:, 0]))
            norms.append(p.n_frames + r.n_frames)
    acc = dtw_costs(mats).reshape(-1, 2).sum(axis=1) / np.asarray(norms, dtype=np.float64)
    return acc.reshape(len(preds), len(refs))


@dataclass(frozen=True)
class TextDependence:
    """Own-sentence top-1 and own/other cost ratio, with the per-prediction values.

    Attributes:
        top1: share of predictions nearest to their own reference.
        own_other_ratio: mean of own cost / mean other cost.
        block: references compared per prediction.
        own_rank: (S,) 0-based rank of the own reference among its block (0 = nearest).
        ratio: (S,) own / mean-other cost per prediction.
    """

    top1: float
    own_other_ratio: float
    block: int
    own_rank: np.ndarray
    ratio: np.ndarray

    def summary(self) -> dict[str, float]:
        """``{"own_top1": ..., "own_other_ratio": ...}`` (Table 1 keys)."""
        return {"own_top1": self.top1, "own_other_ratio": self.own_other_ratio}


def text_dependence(
    preds: Sequence[MetricJoints], refs: Sequence[MetricJoints], *, block: int = 20
) -> TextDependence:
    """Score text dependence of paired predictions / references (see the module docstring).

    Raises:
        MismatchError: different counts; InvalidInputError: fewer than 2 pairs or block < 2.
    """
    if len(preds) != len(refs):
        raise MismatchError(f"{len(preds)} predictions but {len(refs)} references")
    if len(preds) < 2 or block < 2:
        raise InvalidInputError(f"need >= 2 pairs and block >= 2, got {len(preds)}, {block}")
    ranks, ratios = [], []
    for s in range(0, len(preds), block):
        P, R = preds[s : s + block], refs[s : s + block]
        if len(P) < 2:
            break  # a single left-over sentence has no other to compare with
        c = pairwise_costs(P, R)  # (n, n)
        own = np.diag(c)
        others = (c.sum(axis=1) - own) / (len(P) - 1)
        ranks.append((c < own[:, None]).sum(axis=1))
        ratios.append(own / others)
    rank = np.concatenate(ranks)
    ratio = np.concatenate(ratios)
    return TextDependence(
        top1=float(np.mean(rank == 0)),
        own_other_ratio=float(np.mean(ratio)),
        block=block,
        own_rank=rank,
        ratio=ratio,
    )
