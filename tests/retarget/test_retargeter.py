"""Retargeter end to end: limits, face channels dropped, bad input, streaming and blending."""

from __future__ import annotations

import subprocess
import sys

import mink
import numpy as np
import pytest

from robostar_core.motion import Motion, layout
from robostar_retarget import HumanTargets, RetargetConfig, Retargeter, TargetShapeError


@pytest.fixture(scope="module")
def rt():
    return Retargeter()


@pytest.fixture(scope="module")
def rt_raw():
    return Retargeter(config=RetargetConfig(smoothing_sigma=0.0))


def _random_motion(T: int, seed: int, amplitude: float = 0.6) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(T)[:, None] / 24.0
    freq = rng.uniform(0.2, 1.5, (1, layout.DIM))
    phase = rng.uniform(0, 2 * np.pi, (1, layout.DIM))
    return (amplitude * np.sin(2 * np.pi * freq * t + phase)).astype(np.float32)


def test_import_does_not_pull_torch():
    code = "import sys, robostar_retarget; sys.exit('torch' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_output_contract(rt):
    traj = rt.retarget(Motion(_random_motion(20, 0), fps=24.0))
    assert traj.names == rt.spec.joint_names
    assert traj.positions.shape == traj.velocities.shape == (20, 57)
    assert traj.fps == 24.0 and traj.duration == pytest.approx(20 / 24)
    assert any("expression" in c for c in traj.report.dropped_channels)
    assert traj.report.hands == {"left": True, "right": True}
    assert traj.report.elbow_error.shape == (20, 2)
    assert traj.report.hand_tip_error.shape == (20, 2, 5)
    assert np.isfinite(traj.positions).all()


def test_face_channels_do_not_change_the_robot_motion(rt):
    x = _random_motion(12, 1)
    y = x.copy()
    y[:, layout.FACE] = np.random.default_rng(2).normal(0, 2, (12, 13))
    np.testing.assert_array_equal(rt.retarget(x).positions, rt.retarget(y).positions)


def test_every_joint_stays_within_limits_on_a_long_random_motion(rt):
    traj = rt.retarget(_random_motion(480, 3, amplitude=1.6), fps=24.0)
    spec = rt.spec
    assert np.all(traj.positions >= spec.lower) and np.all(traj.positions <= spec.upper)
    assert np.all(np.abs(traj.velocities) <= spec.velocity_limits * (1 + 1e-9))
    assert not traj.report.qp_failures


def test_non_finite_frames_hold_the_last_valid_pose(rt_raw):
    x = _random_motion(12, 4)
    x[5:8, 40] = np.nan
    x[6, 3] = np.inf
    traj = rt_raw.retarget(x)
    assert traj.report.nan_frames == [5, 6, 7]
    arm = rt_raw.arm.spec_index
    for t in (5, 6, 7):  # the arm QP's solution is held exactly
        np.testing.assert_allclose(traj.positions[t, arm], traj.positions[4, arm], atol=1e-12)
    # the hands hold their last target; the rate limiter may still be converging toward it
    hand = rt_raw.hand_index["left"]
    steps = np.abs(np.diff(traj.positions[4:8, hand], axis=0))
    assert np.all(steps[1:] <= steps[:-1] + 1e-12)
    assert np.isnan(traj.report.wrist_error[5:8]).all()
    assert np.isfinite(traj.report.wrist_error[8:]).all()


def test_all_frames_invalid_gives_the_start_pose(rt_raw):
    traj = rt_raw.retarget(np.full((4, layout.DIM), np.nan, np.float32))
    assert traj.report.nan_frames == [0, 1, 2, 3]
    np.testing.assert_allclose(traj.positions, np.broadcast_to(rt_raw.neutral, (4, 57)))


def test_unreachable_targets_are_solved_clamped_and_reported(rt):
    ok = rt.targets(_random_motion(6, 5))
    wrist = ok.wrist.copy()
    wrist[2:4, 0] += np.array([0.0, 2.0, 0.0])  # left wrist 2 m to the left
    tg = HumanTargets(elbow=ok.elbow, wrist=wrist, wrist_rotation=ok.wrist_rotation, hand=ok.hand)
    traj = rt.retarget_targets(tg, fps=24.0)
    assert {2, 3} <= set(traj.report.unreachable_frames)
    assert traj.report.wrist_error[2, 0] > 1.0
    assert np.all(traj.positions >= rt.spec.lower) and np.all(traj.positions <= rt.spec.upper)


def test_qp_failure_falls_back_and_never_raises(rt_raw, monkeypatch):
    def broken(*args, **kwargs):
        raise mink.NoSolutionFound("daqp")

    monkeypatch.setattr(mink, "solve_ik", broken)
    traj = rt_raw.retarget(_random_motion(5, 6))
    assert [t for t, _ in traj.report.qp_failures] == [0, 1, 2, 3, 4]
    arm = rt_raw.arm.spec_index
    np.testing.assert_allclose(traj.positions[:, arm], np.broadcast_to(rt_raw.arm.nominal, (5, 17)))


def test_streaming_frames_hold_on_nan_and_stay_in_limits(rt):
    x = _random_motion(10, 7)
    x[4, 0] = np.nan
    rt.reset()
    outs = [rt.retarget_frame(frame, fps=24.0) for frame in x]
    assert [o.valid for o in outs] == [True] * 4 + [False] + [True] * 5
    arm = rt.arm.spec_index
    np.testing.assert_allclose(outs[4].positions[arm], outs[3].positions[arm], atol=1e-12)
    assert "non-finite" in outs[4].message and np.isnan(outs[4].wrist_error).all()
    for o in outs:
        assert np.all(o.positions >= rt.spec.lower) and np.all(o.positions <= rt.spec.upper)
        assert np.all(np.abs(o.velocities) <= rt.spec.velocity_limits * (1 + 1e-9))
    assert outs[-1].wrist_error.shape == (2,)


def test_a_chunk_at_once_gives_what_frame_by_frame_gives(rt):
    """retarget_frames (the node's path: the chunk's targets at once) == retarget_frame."""
    x = _random_motion(12, 11)
    x[5, 3] = np.nan  # a held frame inside the chunk
    rt.reset()
    one = [rt.retarget_frame(frame, fps=24.0) for frame in x]
    rt.reset()
    chunked = rt.retarget_frames(x[:7], fps=24.0) + rt.retarget_frames(x[7:], fps=24.0)
    assert [o.valid for o in chunked] == [o.valid for o in one]
    for a, b in zip(one, chunked, strict=True):
        np.testing.assert_allclose(b.positions, a.positions, atol=1e-9)
        np.testing.assert_allclose(b.velocities, a.velocities, atol=1e-7)


def test_sentence_jump_is_blended(rt):
    first = rt.retarget(_random_motion(24, 8))
    second = _random_motion(24, 9, amplitude=1.2)
    unblended = rt.retarget(second).positions
    end = first.positions[-1]
    blended = rt.retarget(second, blend_from=end).positions
    jump_unblended = np.abs(unblended[0] - end).max()
    jump_blended = np.abs(blended[0] - end).max()
    assert jump_blended < 0.25 * jump_unblended
    step = np.abs(np.diff(blended, axis=0)).max()
    assert step < 0.5 * jump_unblended
    # streaming: reset(blend_from=...) starts at the given pose
    rt.reset(blend_from=end)
    out = rt.retarget_frame(second[0])
    assert np.abs(out.positions - end).max() < 0.25 * np.abs(unblended[0] - end).max() + 1e-9


@pytest.mark.parametrize("shape", [(5, 132), (0, 133), (133,)])
def test_bad_motion_shapes_raise(rt, shape):
    with pytest.raises(TargetShapeError, match="133"):
        rt.retarget(np.zeros(shape, np.float32))


def test_bad_frame_and_blend_shapes_raise(rt):
    with pytest.raises(TargetShapeError, match=r"\(133,\)"):
        rt.retarget_frame(np.zeros(134, np.float32))
    with pytest.raises(TargetShapeError, match="blend_from"):
        rt.reset(blend_from=np.zeros(3))


def test_human_left_arm_forward_moves_the_robot_left_arm_forward(rt_raw):
    x = np.zeros((30, layout.DIM), np.float32)
    left_shoulder = layout.BODY_JOINT_NAMES.index("left_shoulder")
    x[:, 3 * left_shoulder + 1] = -np.pi / 2  # about +y (up): body-left arm -> forward
    right_shoulder = layout.BODY_JOINT_NAMES.index("right_shoulder")
    x[:, 3 * right_shoulder + 2] = 1.3  # about +z (forward): right arm (-x) down by the side
    traj = rt_raw.retarget(x)
    fr = rt_raw.arm.frames(traj.positions[-1:, rt_raw.arm.spec_index])
    shoulder = rt_raw.anchors.shoulder
    left = fr["wrist"][0, 0] - shoulder[0]
    right = fr["wrist"][0, 1] - shoulder[1]
    assert left[0] > 0.3 and abs(left[1]) < 0.05 and abs(left[2]) < 0.05  # straight ahead
    assert right[2] < -0.3  # hanging down
    palm_x = fr["wrist_rotation"][0, 0][:, 0]  # palmar axis of the left palm
    assert palm_x @ np.array([0.0, 0.0, -1.0]) > 0.9  # palm still faces down
    summary = traj.report.summary()
    assert summary["wrist_cm"] < 2.0 and summary["nan_frames"] == 0


def test_single_frame_is_reached_without_a_known_start_pose(rt):
    traj = rt.retarget(Motion(np.zeros((1, layout.DIM), np.float32), fps=30.0))
    assert traj.positions.shape == (1, 57) and traj.fps == 30.0
    assert np.nanmax(traj.report.wrist_error) < 0.01  # settled, not rate-limited from neutral
    rt.reset()
    out = rt.retarget_frame(np.zeros(layout.DIM, np.float32), fps=30.0)
    assert out.wrist_error.max() < 0.01


@pytest.mark.parametrize(("field", "value"), [("smoothing_sigma", -1.0), ("settle_iterations", 0)])
def test_bad_retarget_config_raises(field, value):
    from robostar_retarget import ConfigError

    with pytest.raises(ConfigError, match=field):
        RetargetConfig(**{field: value})


def test_warm_up_leaves_no_state_behind() -> None:
    """A warmed-up retargeter streams a sentence exactly like a fresh one."""
    x = _random_motion(30, seed=7, amplitude=0.4)
    fresh, warmed = Retargeter(), Retargeter()
    assert warmed.warm_up() > 0.0
    for frame in x:
        a, b = fresh.retarget_frame(frame), warmed.retarget_frame(frame)
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.velocities, b.velocities)
