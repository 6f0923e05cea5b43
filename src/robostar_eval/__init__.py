"""Evaluation suite of paper appendix A.5: geometry (DTW-JPE, DTW-PA-JPE), motion dynamics
(Dynamic Degree, Magnitude Ratio, Freeze-tail) and back-translation BLEU.

The geometric and dynamics metrics are numpy only; the back-translator needs torch.
"""

from robostar_eval.dtw import dtw_cost, dtw_costs, dtw_path
from robostar_eval.dynamics import (
    DynamicsReference,
    DynamicsScores,
    dynamics_scores,
    fit_reference,
    zscore_stats,
)
from robostar_eval.exceptions import (
    CheckpointError,
    EvalError,
    InvalidInputError,
    MismatchError,
    SequenceTooShortError,
)
from robostar_eval.geometry import GeometryScores, MetricJoints, geometry_scores
from robostar_eval.procrustes import (
    SimilarityTransform,
    fit_similarity,
    pairwise_pa_errors,
)

__all__ = [
    "CheckpointError",
    "DynamicsReference",
    "DynamicsScores",
    "EvalError",
    "GeometryScores",
    "InvalidInputError",
    "MetricJoints",
    "MismatchError",
    "SequenceTooShortError",
    "SimilarityTransform",
    "dtw_cost",
    "dtw_costs",
    "dtw_path",
    "dynamics_scores",
    "fit_reference",
    "fit_similarity",
    "geometry_scores",
    "pairwise_pa_errors",
    "zscore_stats",
]
