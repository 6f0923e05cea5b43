"""Table 6 metrics and the fingerspelling check."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_retarget import Retargeter, load_robot
from robostar_retarget.letter_check import check_letters, letter_motion
from robostar_retarget.metrics import bound_fraction, table6_rows, violation_fraction
from robostar_retarget.trajectory import JointTrajectory, RetargetReport


@pytest.fixture(scope="module")
def spec():
    return load_robot()[1]


def test_bound_fraction_hand_computed(spec):
    q = np.tile(spec.clamp(np.zeros(spec.n)), (4, 1))
    arm = spec.group_indices("left_arm")
    q[0, arm[0]] = spec.lower[arm[0]]
    q[1, arm[3]] = spec.upper[arm[3]] - 1e-4  # within the tolerance
    q[2, arm[3]] = spec.upper[arm[3]] - 1e-2  # not on the bound
    # 4 frames x 14 arm joints, 2 entries on a bound
    assert bound_fraction(q, spec) == pytest.approx(2 / 56)
    assert violation_fraction(q, spec) == 0.0
    q[3, 0] = spec.upper[0] + 0.1
    assert violation_fraction(q, spec) == pytest.approx(1 / (4 * spec.n))


def test_table6_rows_mean_and_std_over_sequences(spec):
    def traj(err: float) -> JointTrajectory:
        T = 3
        rep = RetargetReport(
            n_frames=T,
            elbow_error=np.full((T, 2), err),
            wrist_error=np.full((T, 2), 2 * err),
            wrist_orientation_error=np.full((T, 2), np.pi / 180.0),
        )
        z = np.zeros((T, spec.n))
        return JointTrajectory(spec.joint_names, z, z, 24.0, rep)

    rows = table6_rows([traj(0.01), traj(0.03)], spec)
    assert rows["elbow_cm"]["mean"] == pytest.approx(2.0)
    assert rows["elbow_cm"]["std"] == pytest.approx(1.0)
    assert rows["wrist_cm"]["mean"] == pytest.approx(4.0)
    assert rows["wrist_orientation_deg"]["mean"] == pytest.approx(1.0)
    assert rows["sequences"] == 2 and rows["frames"] == 6


def test_fingerspelling_check_reproduces_open_and_closed_letters():
    from robostar_core.motion.hand import hand_pose, to_mean_relative

    poses = {
        "B": to_mean_relative(hand_pose(np.r_[np.zeros(12), 0.6, 0.8, 0.4], side="right",
                                        thumb_opposition=0.8), "right"),
        "S": to_mean_relative(hand_pose(np.r_[np.full(12, 1.4), 0.3, 0.5, 0.3], side="right"),
                              "right"),
    }  # fmt: skip
    res = check_letters(Retargeter(), poses)
    assert set(res) == {"B", "S"}
    b, s = res["B"].joints.reshape(5, 4), res["S"].joints.reshape(5, 4)
    assert np.abs(b[1:, [0, 2, 3]]).max() < 0.25  # B: straight fingers 2-5
    assert s[1:, [0, 2, 3]].min() > 1.0  # S: fist
    assert np.median(res["B"].tip_error_mm) < 5.0
    assert letter_motion(poses["B"]).shape == (1, 133)
