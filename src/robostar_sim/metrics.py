"""Table 6 execution metrics: how well the simulated robot followed a commanded reference.

Paper appendix "Physical Embodiment Evaluation": between the commanded retargeted reference and the
simulated configuration, per sequence, then mean ± std across sequences:

* elbow and wrist position error [cm] (forward kinematics of both configurations on the same
  model, mean over frames and both sides);
* geodesic wrist orientation error [deg];
* joint-angle MAE [deg] over the commanded joints;
* kinematic feasibility: the fraction of executed joint entries past their range and the largest
  excess [deg]; and, for the reference, the fraction of commanded entries on a bound.

Frames: the project robot has sites `{side}_elbow` and `{side}_wrist` (the wrist site carries the
palm orientation); models without them fall back to the bodies `{side}_elbow_link` and
`{side}_wrist_yaw_link`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from robostar_sim.exceptions import ShapeMismatchError, UnknownFrameError
from robostar_sim.model import SimModel

__all__ = ["ExecutionMetrics", "aggregate", "execution_metrics"]

SIDES = ("left", "right")
_BOUND_TOL = 1e-6  # [rad] an entry this close to a limit counts as "on the bound"


@dataclass(frozen=True)
class ExecutionMetrics:
    """Execution metrics of one sequence.

    Attributes:
        elbow_cm: Mean elbow position error [cm].
        wrist_cm: Mean wrist position error [cm].
        wrist_orientation_deg: Mean geodesic wrist orientation error [deg].
        joint_mae_deg: Joint-angle mean absolute error over frames and joints [deg].
        out_of_range_fraction: Fraction of executed (frame, joint) entries past the joint range.
        max_excess_deg: Largest executed excess past a joint range [deg] (0 if none).
        on_bound_fraction: Fraction of commanded (frame, joint) entries on a joint bound.
        frames: Number of frames scored.
    """

    elbow_cm: float
    wrist_cm: float
    wrist_orientation_deg: float
    joint_mae_deg: float
    out_of_range_fraction: float
    max_excess_deg: float
    on_bound_fraction: float
    frames: int


class _Frames:
    """Elbow / wrist frames of a model: sites if it has them, else bodies."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.items: list[tuple[str, str, int]] = []  # (what, kind, id)
        for side in SIDES:
            for what, site, body in (
                ("elbow", f"{side}_elbow", f"{side}_elbow_link"),
                ("wrist", f"{side}_wrist", f"{side}_wrist_yaw_link"),
            ):
                sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
                if sid >= 0:
                    self.items.append((what, "site", sid))
                    continue
                bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
                if bid < 0:
                    raise UnknownFrameError(f"model has neither site {site!r} nor body {body!r}")
                self.items.append((what, "body", bid))

    def read(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Positions (4, 3) [m], rotations (4, 3, 3): L elbow, L wrist, R elbow, R wrist."""
        pos = np.empty((len(self.items), 3))
        rot = np.empty((len(self.items), 3, 3))
        for k, (_, kind, i) in enumerate(self.items):
            if kind == "site":
                pos[k], rot[k] = data.site_xpos[i], data.site_xmat[i].reshape(3, 3)
            else:
                pos[k], rot[k] = data.xpos[i], data.xmat[i].reshape(3, 3)
        return pos, rot


def _forward(sim_model: SimModel, qadr: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, ...]:
    model = sim_model.model
    data = mujoco.MjData(model)
    frames = _Frames(model)
    T = q.shape[0]
    pos = np.empty((T, len(frames.items), 3))
    rot = np.empty((T, len(frames.items), 3, 3))
    for t in range(T):
        data.qpos[qadr] = q[t]
        mujoco.mj_kinematics(model, data)
        pos[t], rot[t] = frames.read(data)
    kinds = np.array([what for what, _, _ in frames.items])
    return pos, rot, kinds


def execution_metrics(
    sim_model: SimModel,
    names: Sequence[str],
    reference: np.ndarray,
    executed: np.ndarray,
) -> ExecutionMetrics:
    """Execution metrics of one sequence.

    Args:
        sim_model: The simulation model (its joint limits and kinematics are used).
        names: Joint names of the columns.
        reference: Commanded joint positions [rad], shape (T, n).
        executed: Simulated joint positions at the same frames [rad], shape (T, n).

    Raises:
        ShapeMismatchError: Shapes disagree, or T == 0.
        UnknownJointError: A name is not in the model.
        UnknownFrameError: The model lacks elbow / wrist frames.
    """
    names = list(names)
    ref = np.asarray(reference, dtype=np.float64)
    exe = np.asarray(executed, dtype=np.float64)
    if ref.ndim != 2 or ref.shape != exe.shape or ref.shape[1] != len(names) or ref.shape[0] == 0:
        raise ShapeMismatchError(
            f"reference {ref.shape} and executed {exe.shape} must both be (T > 0, {len(names)})"
        )
    idx = np.array([sim_model.index(n) for n in names])
    qadr = sim_model.qpos_adr[idx]
    lower, upper = sim_model.lower[idx], sim_model.upper[idx]

    p_ref, r_ref, kinds = _forward(sim_model, qadr, ref)
    p_exe, r_exe, _ = _forward(sim_model, qadr, exe)
    dist = np.linalg.norm(p_ref - p_exe, axis=-1)  # (T, 4) [m]
    rel = np.einsum("tkji,tkjl->tkil", r_ref, r_exe)  # R_ref^T R_exe
    cos = np.clip((np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.degrees(np.arccos(cos))  # (T, 4)
    elbow, wrist = kinds == "elbow", kinds == "wrist"

    excess = np.maximum(exe - upper, 0.0) + np.maximum(lower - exe, 0.0)  # (T, n) [rad]
    on_bound = (np.abs(ref - lower) <= _BOUND_TOL) | (np.abs(ref - upper) <= _BOUND_TOL)
    return ExecutionMetrics(
        elbow_cm=float(100.0 * dist[:, elbow].mean()),
        wrist_cm=float(100.0 * dist[:, wrist].mean()),
        wrist_orientation_deg=float(angle[:, wrist].mean()),
        joint_mae_deg=float(np.degrees(np.abs(ref - exe)).mean()),
        out_of_range_fraction=float(np.count_nonzero(excess > 0) / excess.size),
        max_excess_deg=float(np.degrees(excess.max())),
        on_bound_fraction=float(np.count_nonzero(on_bound) / on_bound.size),
        frames=int(ref.shape[0]),
    )


def aggregate(metrics: Sequence[ExecutionMetrics]) -> dict[str, dict[str, float]]:
    """Mean and std across sequences of every metric (Table 6 reports mean ± std).

    `max_excess_deg` is also given as the maximum across sequences, `frames` as the total.
    """
    if not metrics:
        raise ShapeMismatchError("aggregate() needs at least one sequence")
    rows = [asdict(m) for m in metrics]
    out: dict[str, dict[str, float]] = {}
    for key in rows[0]:
        values = np.array([r[key] for r in rows], dtype=np.float64)
        out[key] = {"mean": float(values.mean()), "std": float(values.std())}
    out["max_excess_deg"]["max"] = float(max(m.max_excess_deg for m in metrics))
    out["frames"]["total"] = float(sum(m.frames for m in metrics))
    return out
