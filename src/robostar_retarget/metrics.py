"""Retargeting metrics of the paper's Table 6 (retargeting rows) and kinematic feasibility.

All errors are measured in the robot task space used by the retargeting objective (after
the torso transform and morphology scaling): elbow and wrist position error [cm], wrist
orientation geodesic error [deg]; per sequence the mean over frames, then mean +- std over
sequences. Feasibility: the fraction of arm-joint entries lying on a joint bound.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robostar_retarget.robot import RobotSpec
from robostar_retarget.trajectory import JointTrajectory

BOUND_TOLERANCE = 1e-3  # [rad] an entry within this of a limit counts as "on the bound"


def bound_fraction(
    positions: np.ndarray,
    spec: RobotSpec,
    *,
    groups: Sequence[str] = ("left_arm", "right_arm"),
    tol: float = BOUND_TOLERANCE,
) -> float:
    """Fraction of (T, n) trajectory entries of ``groups`` within ``tol`` of a limit [0-1]."""
    idx = np.concatenate([spec.group_indices(g) for g in groups])
    q = np.asarray(positions)[:, idx]
    on = (q <= spec.lower[idx] + tol) | (q >= spec.upper[idx] - tol)
    return float(on.mean()) if on.size else float("nan")


def violation_fraction(positions: np.ndarray, spec: RobotSpec, *, tol: float = 1e-9) -> float:
    """Fraction of (T, n) entries outside the joint limits by more than ``tol`` [rad]."""
    q = np.asarray(positions)
    return float(((q < spec.lower - tol) | (q > spec.upper + tol)).mean())


def sequence_metrics(traj: JointTrajectory, spec: RobotSpec) -> dict[str, float]:
    """Per-sequence means: ``elbow_cm``, ``wrist_cm``, ``wrist_orientation_deg``,
    ``fingertip_cm``, ``arm_bound_fraction``, ``violation_fraction``."""
    r = traj.report

    def nanmean(x: np.ndarray | None, scale: float) -> float:
        if x is None or not np.isfinite(x).any():
            return float("nan")
        return float(np.nanmean(x) * scale)

    return {
        "elbow_cm": nanmean(r.elbow_error, 100.0),
        "wrist_cm": nanmean(r.wrist_error, 100.0),
        "wrist_orientation_deg": nanmean(r.wrist_orientation_error, 180.0 / np.pi),
        "fingertip_cm": nanmean(r.hand_tip_error, 100.0),
        "arm_bound_fraction": bound_fraction(traj.positions, spec),
        "violation_fraction": violation_fraction(traj.positions, spec),
    }


def table6_rows(trajs: Sequence[JointTrajectory], spec: RobotSpec) -> dict[str, object]:
    """Mean +- std over sequences of :func:`sequence_metrics`, plus frame counts.

    Returns ``{metric: {"mean": m, "std": s}, ..., "sequences": S, "frames": F}``.
    """
    per = [sequence_metrics(t, spec) for t in trajs]
    out: dict[str, object] = {}
    for key in per[0] if per else ():
        vals = np.array([p[key] for p in per], dtype=float)
        vals = vals[np.isfinite(vals)]
        out[key] = {
            "mean": float(vals.mean()) if vals.size else float("nan"),
            "std": float(vals.std()) if vals.size else float("nan"),
        }
    out["sequences"] = len(per)
    out["frames"] = int(sum(t.n_frames for t in trajs))
    return out
