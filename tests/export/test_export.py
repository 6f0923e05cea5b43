"""Exports are readable by the tools that own the formats and round-trip the data."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from robostar.export import (
    read_smplx_npz,
    write_joint_csv,
    write_pose,
    write_smplx_npz,
    write_smplx_pkl,
)
from robostar_core.motion import Motion
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_data.how2sign import load_split


def motion() -> Motion:
    rng = np.random.default_rng(0)
    data = (0.2 * rng.normal(size=(30, 133))).astype(np.float32)
    return Motion(data, fps=24.0, text="hello there", name="clip_0")


def _letter_pose():
    """A letter of sign.mt's ASL fingerspelling lexicon (MediaPipe Holistic, 500 x 500)."""
    import spoken_to_signed
    from pose_format import Pose

    folder = Path(spoken_to_signed.__file__).parent / "assets" / "fingerspelling_lexicon" / "ase"
    return Pose.read(sorted(folder.glob("*.pose"))[0].read_bytes())


def test_compact_pose_file_holds_the_fk_keypoints(tmp_path: Path) -> None:
    from pose_format import Pose

    m = motion()
    path = write_pose(m, tmp_path / "m.pose", layout_name="compact")
    pose = Pose.read(path.read_bytes())
    assert [c.name for c in pose.header.components] == ["BODY", "LEFT_HAND", "RIGHT_HAND"]
    assert pose.body.fps == 24.0
    data = np.asarray(pose.body.data)
    assert data.shape == (30, 1, 12 + 21 + 21, 3)
    fk = BuiltinSkeleton().forward(m.data)
    np.testing.assert_allclose(data[:, 0, :12], fk.metric_body(), atol=1e-5)
    np.testing.assert_allclose(data[:, 0, 33:], fk.hand_keypoints("right"), atol=1e-5)


def test_holistic_pose_is_what_sign_mt_tools_read(tmp_path: Path) -> None:
    """pose-format calls it holistic; its components, points and limbs are sign.mt's own (face
    limbs aside); the skeleton's points are placed, the others have confidence 0."""
    from pose_format import Pose
    from pose_format.utils.generic import detect_known_pose_format

    m = motion()
    pose = Pose.read(write_pose(m, tmp_path / "m.pose").read_bytes())
    assert detect_known_pose_format(pose) == "holistic"
    letter = _letter_pose()
    for ours, theirs in zip(pose.header.components, letter.header.components, strict=True):
        assert (ours.name, ours.points) == (theirs.name, theirs.points)
        if ours.name != "FACE_LANDMARKS":
            assert sorted(ours.limbs) == sorted(theirs.limbs)
    assert (pose.header.dimensions.width, pose.header.dimensions.height) == (500, 500)
    h = pose.header
    conf = pose.body.confidence[:, 0]
    assert conf[:, h.get_point_index("POSE_LANDMARKS", "LEFT_WRIST")].min() == 1.0
    for missing in ("LEFT_EYE_INNER", "MOUTH_LEFT", "LEFT_HEEL", "RIGHT_FOOT_INDEX"):
        i = h.get_point_index("POSE_LANDMARKS", missing)
        assert conf[:, i].max() == 0.0 and np.all(np.asarray(pose.body.data)[:, 0, i] == 0)
    face = [h.get_point_index("FACE_LANDMARKS", str(k)) for k in range(478)]
    assert conf[:, face].sum(axis=1).tolist() == [1.0] * 30  # the nose tip only
    # world landmarks: metres, MediaPipe axes (y down), hips' midpoint at the origin
    fk = BuiltinSkeleton().forward(m.data)
    w = np.asarray(pose.body.data)[:, 0]
    wrist = w[:, h.get_point_index("POSE_WORLD_LANDMARKS", "LEFT_WRIST")]
    hips = 0.5 * (fk.joint("left_hip") + fk.joint("right_hip"))
    np.testing.assert_allclose(wrist, (fk.joint("left_wrist") - hips) * [1, -1, -1], atol=1e-5)
    hand = w[:, h.get_point_index("RIGHT_HAND_LANDMARKS", "WRIST")]
    np.testing.assert_allclose(hand, w[:, h.get_point_index("POSE_LANDMARKS", "RIGHT_WRIST")])


def test_spoken_to_signed_concatenates_ours_with_its_own_letters(tmp_path: Path) -> None:
    from pose_format import Pose
    from spoken_to_signed.gloss_to_pose.concatenate import concatenate_poses

    from robostar_data.synth import SynthSign

    clip = SynthSign(0, n_sentences=60, n_oov=0).split("val")[0]  # real signing: hands raised
    path = write_pose(clip, tmp_path / "s.pose")
    ours = [Pose.read(path.read_bytes()) for _ in range(2)]
    joined = concatenate_poses([*ours, _letter_pose()])
    assert joined.body.data.shape[0] > 10 and np.isfinite(np.ma.getdata(joined.body.data)).all()


def test_pose_formats_visualizer_renders_a_frame(tmp_path: Path) -> None:
    from pose_format import Pose
    from pose_format.pose_visualizer import PoseVisualizer

    pose = Pose.read(write_pose(motion(), tmp_path / "m.pose").read_bytes())
    frame = next(iter(PoseVisualizer(pose).draw()))
    assert frame.shape == (500, 500, 3)
    assert (frame != 255).any(axis=-1).sum() > 500  # limbs drawn on the white canvas


def test_pose_file_frame_and_side_by_side_picture(tmp_path: Path) -> None:
    from robostar.plots import plot_side_by_side, pose_file_frame

    path = write_pose(motion(), tmp_path / "m.pose")
    first, last = pose_file_frame(path, 0), pose_file_frame(path, 29)
    assert first.shape == (500, 500, 3) and first.dtype == np.uint8
    assert (first != 255).any(axis=-1).sum() > 500  # drawn, as pose-format draws it
    assert (first[:20, :20] == 255).all()  # world landmarks (metres) are not drawn at the origin
    with pytest.raises(IndexError, match="30 frames"):
        pose_file_frame(path, 30)
    robot = np.zeros((480, 480, 3), np.uint8)
    png = plot_side_by_side([first, robot], ["pose", "robot"], tmp_path / "s.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not np.array_equal(first, last)  # a moving clip: the frames differ


@pytest.mark.parametrize("style", ["amass", "smplx"])
def test_smplx_npz_has_the_documented_keys_and_round_trips_exactly(tmp_path: Path, style) -> None:
    m = motion()
    path = write_smplx_npz(m, tmp_path / "m.npz", style=style)
    z = np.load(path)
    T = 30
    if style == "amass":
        want = {"poses": (T, 165), "trans": (T, 3), "betas": (16,), "gender": (),
                "mocap_frame_rate": (), "mocap_framerate": (),
                "surface_model_type": ()}  # fmt: skip
        np.testing.assert_allclose(z["poses"][:, 120:165], m.data[:, 75:120])  # right hand
        assert str(z["surface_model_type"]) == "smplx" and float(z["mocap_frame_rate"]) == 24.0
    else:
        want = {k: (T, n) for k, n in (("global_orient", 3), ("body_pose", 63),
                ("left_hand_pose", 45), ("right_hand_pose", 45), ("jaw_pose", 3),
                ("leye_pose", 3), ("reye_pose", 3), ("betas", 10), ("transl", 3))}  # fmt: skip
    for key, shape in want.items():
        assert z[key].shape == shape, key
    assert z["expression"].shape == (T, 10) and not bool(z["flat_hand_mean"])
    assert all(z[k].dtype == np.float32 for k in want if z[k].dtype.kind == "f")
    back = read_smplx_npz(path)
    np.testing.assert_array_equal(back.data, m.data)
    assert back.fps == 24.0 and back.text == "hello there"


def test_how2sign_layout_round_trips(tmp_path: Path) -> None:
    m = motion()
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
