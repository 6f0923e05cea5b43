"""Table 6 execution metrics: zero at identity, hand-computed single-joint offsets, feasibility."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robostar_sim.exceptions import ShapeMismatchError, UnknownFrameError, UnknownJointError
from robostar_sim.metrics import ExecutionMetrics, aggregate, execution_metrics
from robostar_sim.model import build_sim_model

ARM = [
    "left_shoulder_pitch_joint",
    "left_elbow_joint",
    "right_elbow_joint",
    "left_wrist_roll_joint",
]


def test_identical_configurations_score_zero(test_sim_model) -> None:
    rng = np.random.default_rng(0)
    q = rng.uniform(-0.5, 0.5, size=(5, len(ARM)))
    m = execution_metrics(test_sim_model, ARM, q, q)
    assert m.elbow_cm == m.wrist_cm == m.joint_mae_deg == 0.0
    assert m.wrist_orientation_deg == pytest.approx(0.0, abs=1e-5)
    assert m.out_of_range_fraction == 0.0 and m.max_excess_deg == 0.0
    assert m.frames == 5


def test_single_elbow_offset_matches_hand_computation(test_sim_model) -> None:
    """Left elbow off by δ: its elbow frame does not move; the left wrist moves on a circle of
    radius r (distance of the wrist origin from the elbow axis): chord 2 r sin(δ/2); the wrist
    turns by δ. Scores average both sides, the right side being exact."""
    delta = 0.2
    ref = np.zeros((3, len(ARM)))
    exe = ref.copy()
    exe[:, 1] = delta
    m = execution_metrics(test_sim_model, ARM, ref, exe)
    # wrist_yaw_link origin in the elbow frame: (0.1, ±0.00189, -0.01) + (0.038 + 0.046, 0, 0);
    # the elbow axis is y, so r = |(x, z)|
    r = np.hypot(0.1 + 0.038 + 0.046, -0.01)
    assert m.elbow_cm == pytest.approx(0.0, abs=1e-9)
    assert m.wrist_cm == pytest.approx(100 * 2 * r * np.sin(delta / 2) / 2, rel=1e-6)
    assert m.wrist_orientation_deg == pytest.approx(np.degrees(delta) / 2, rel=1e-6)
    assert m.joint_mae_deg == pytest.approx(np.degrees(delta) / len(ARM))


def test_out_of_range_entries_and_bound_entries(test_sim_model) -> None:
    i = test_sim_model.index("left_elbow_joint")
    upper = test_sim_model.upper[i]
    ref = np.zeros((4, len(ARM)))
    ref[0, 1] = upper  # one commanded entry on the bound
    exe = ref.copy()
    exe[2, 1] = upper + 0.1  # one executed entry 0.1 rad past the range
    m = execution_metrics(test_sim_model, ARM, ref, exe)
    assert m.out_of_range_fraction == pytest.approx(1 / 16)
    assert m.max_excess_deg == pytest.approx(np.degrees(0.1))
    assert m.on_bound_fraction == pytest.approx(1 / 16)


def test_aggregate_mean_std_and_totals() -> None:
    a = ExecutionMetrics(1.0, 2.0, 3.0, 4.0, 0.1, 5.0, 0.0, 10)
    b = ExecutionMetrics(3.0, 2.0, 5.0, 4.0, 0.3, 9.0, 0.2, 30)
    agg = aggregate([a, b])
    assert agg["elbow_cm"] == {"mean": 2.0, "std": 1.0}
    assert agg["max_excess_deg"]["max"] == 9.0
    assert agg["frames"]["total"] == 40
    with pytest.raises(ShapeMismatchError):
        aggregate([])


def test_bad_input_raises(test_sim_model) -> None:
    with pytest.raises(ShapeMismatchError):
        execution_metrics(test_sim_model, ARM, np.zeros((3, 4)), np.zeros((2, 4)))
    with pytest.raises(ShapeMismatchError):
        execution_metrics(test_sim_model, ARM, np.zeros((0, 4)), np.zeros((0, 4)))
    with pytest.raises(UnknownJointError):
        execution_metrics(test_sim_model, ["x_joint"], np.zeros((1, 1)), np.zeros((1, 1)))


def test_model_without_elbow_frames_raises() -> None:
    xml = """<mujoco><worldbody><body name="b"><joint name="left_elbow_joint"/>
    <geom size="0.1" mass="1"/></body></worldbody></mujoco>"""
    sm = build_sim_model(mujoco.MjSpec.from_string(xml))
    with pytest.raises(UnknownFrameError, match="left_elbow"):
        execution_metrics(sm, ["left_elbow_joint"], np.zeros((1, 1)), np.zeros((1, 1)))
