"""Exports are readable by the tools that own the formats and round-trip the data."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from robostar_generator.data.how2sign import load_split
from robostar_generator.export import write_joint_csv, write_pose, write_smplx_npz, write_smplx_pkl
from robostar_generator.motion import Motion
from robostar_generator.motion.fk import BuiltinSkeleton


def motion() -> Motion:
    rng = np.random.default_rng(0)
    data = (0.2 * rng.normal(size=(30, 133))).astype(np.float32)
    return Motion(data, fps=24.0, text="hello there", name="clip_0")


def test_pose_file_opens_with_pose_format_and_holds_the_fk_keypoints(tmp_path: Path) -> None:
    from pose_format import Pose

    m = motion()
    path = write_pose(m, tmp_path / "m.pose")
    pose = Pose.read(path.read_bytes())
    assert [c.name for c in pose.header.components] == ["BODY", "LEFT_HAND", "RIGHT_HAND"]
    assert pose.body.fps == 24.0
    data = np.asarray(pose.body.data)
    assert data.shape == (30, 1, 12 + 21 + 21, 3)
    fk = BuiltinSkeleton().forward(m.data)
    np.testing.assert_allclose(data[:, 0, :12], fk.metric_body(), atol=1e-5)
    np.testing.assert_allclose(data[:, 0, 33:], fk.hand_keypoints("right"), atol=1e-5)


def test_smplx_npz_and_how2sign_layout_round_trip(tmp_path: Path) -> None:
    m = motion()
    z = np.load(write_smplx_npz(m, tmp_path / "m.npz"))
    assert z["body_pose"].shape == (30, 63) and float(z["fps"]) == 24.0
    np.testing.assert_allclose(z["rhand_pose"], m.data[:, 75:120])
    write_smplx_pkl(m, tmp_path / "h2s", split="test")
    [back] = load_split(tmp_path / "h2s", "test")
    np.testing.assert_allclose(back.data, m.data, atol=1e-6)
    assert back.text == "hello there"


def test_joint_csv(tmp_path: Path) -> None:
    q = np.arange(12, dtype=float).reshape(4, 3) / 10
    path = write_joint_csv(["a", "b", "c"], q, 20.0, tmp_path / "q.csv", velocities=q * 2)
    rows = list(csv.reader(path.open()))
    assert rows[0] == ["time_s", "a", "b", "c", "a_vel", "b_vel", "c_vel"]
    assert [float(x) for x in rows[2]] == [0.05, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0]
