"""JointReferenceFollower and TorquePD: hand-computed cases, limits, staleness, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_sim.controller import (
    FollowerConfig,
    FollowerState,
    JointReferenceFollower,
    TorquePD,
)
from robostar_sim.exceptions import (
    ConfigError,
    InvalidReferenceError,
    ShapeMismatchError,
    UnknownJointError,
)

NAMES = ("left_elbow_joint", "left_wrist_roll_joint")
LOWER = np.array([-1.0, -2.0])
UPPER = np.array([2.0, 2.0])
DT = 0.002


def make(**cfg: float) -> JointReferenceFollower:
    return JointReferenceFollower(
        NAMES, LOWER, UPPER, max_velocity=np.array([100.0, 100.0]), config=FollowerConfig(**cfg)
    )


def run(f: JointReferenceFollower, t0: float, t1: float, q: np.ndarray):
    """Update at 500 Hz from t0 to t1 (inclusive), return the list of commands."""
    out = []
    for k in range(round((t1 - t0) / DT) + 1):
        out.append(f.update(t0 + k * DT, q))
    return out


def test_linear_interpolation_matches_hand_computed_values() -> None:
    f = make(reference_timeout_s=2.0)  # the 1 s gap between the two frames is not a new sentence
    f.add_reference(0.0, NAMES, [0.0, 0.0])
    f.add_reference(1.0, NAMES, [1.0, -0.5])
    cmd = f.update(0.0, np.zeros(2))  # first frame already reached: ramp-in ends at once
    assert f.state is FollowerState.TRACKING
    np.testing.assert_allclose(cmd.q, [0.0, 0.0])
    cmds = run(f, DT, 0.25, np.zeros(2))
    np.testing.assert_allclose(cmds[-1].q, [0.25, -0.125], atol=1e-12)
    np.testing.assert_allclose(cmds[-1].dq, [1.0, -0.5], atol=1e-12)
    assert f.playback_time(0.25) == pytest.approx(0.25)


def test_hermite_interpolation_reproduces_a_cubic() -> None:
    f = make(reference_timeout_s=1.0)
    ts = np.array([0.0, 0.5, 1.0])
    for t in ts:  # q(t) = t^3 - t, dq = 3 t^2 - 1 on the first joint
        f.add_reference(t, NAMES[:1], [t**3 - t], [3 * t**2 - 1])
    f.update(0.0, np.zeros(2))
    cmd = run(f, DT, 0.7, np.zeros(2))[-1]
    assert cmd.q[0] == pytest.approx(0.7**3 - 0.7, abs=1e-9)
    assert cmd.dq[0] == pytest.approx(3 * 0.7**2 - 1, abs=1e-9)


def test_tracking_commands_carry_the_reference_acceleration() -> None:
    """On the cubic q = t³ - t the command's ddq is 6 t (the Hermite segment reproduces it);
    on a linear segment it is 0; before TRACKING there is none."""
    f = make(reference_timeout_s=1.0)
    for t in (0.0, 0.5, 1.0):
        f.add_reference(t, NAMES[:1], [t**3 - t], [3 * t**2 - 1])
    f.update(0.0, np.zeros(2))  # the ramp-in to the first frame (no acceleration)
    cmds = run(f, DT, 0.7, np.zeros(2))
    assert cmds[-1].ddq[0] == pytest.approx(6 * 0.7, abs=1e-9)
    assert cmds[-1].ddq[1] == 0.0  # never named: held
    g = make(reference_timeout_s=2.0)
    g.add_reference(0.0, NAMES, [0.0, 0.0])
    g.add_reference(1.0, NAMES, [1.0, -0.5])
    g.update(0.0, np.zeros(2))
    np.testing.assert_array_equal(run(g, DT, 0.3, np.zeros(2))[-1].ddq, [0.0, 0.0])
    idle = make()
    assert idle.update(0.0, np.zeros(2)).ddq is None


def test_references_are_clamped_to_joint_limits() -> None:
    f = make()
    f.add_reference(0.0, NAMES, [0.0, 0.0])
    f.add_reference(0.1, NAMES, [5.0, -9.0])
    run(f, 0.0, 0.3, np.zeros(2))
    cmd = f.update(0.3 + DT, np.zeros(2))
    np.testing.assert_allclose(cmd.q, UPPER[:1].tolist() + LOWER[1:].tolist())
    assert f.clamped_entries == 2


def test_ramp_in_is_velocity_limited_and_a_late_sentence_plays_late() -> None:
    f = make(ramp_in_velocity=0.5, reference_timeout_s=1.0)
    f.add_reference(0.0, NAMES, [1.0, 0.0])
    f.add_reference(0.5, NAMES, [1.5, 0.0])
    cmds = run(f, 0.0, 1.0, np.zeros(2))
    assert all(c.state is FollowerState.RAMP_IN for c in cmds)
    steps = np.diff([c.q[0] for c in cmds])
    assert np.max(np.abs(steps)) <= 0.5 * DT + 1e-12
    assert cmds[-1].q[0] == pytest.approx(0.5, abs=1e-9)  # 0.5 rad/s for 1 s
    cmds = run(f, 1.0 + DT, 2.0 + DT, np.zeros(2))
    assert cmds[-1].state is FollowerState.TRACKING
    t_done = next(
        1.0 + DT + k * DT for k, c in enumerate(cmds) if c.state is FollowerState.TRACKING
    )
    assert t_done == pytest.approx(2.0, abs=2 * DT)
    # the first stamp (0.0) passed during the ramp: the sentence plays 2 s late, none skipped
    assert f.playback_time(t_done) == pytest.approx(0.0)
    assert f.update(t_done + 0.25, np.zeros(2)).q[0] == pytest.approx(1.25)


def test_stamps_in_the_future_are_played_at_their_time() -> None:
    f = make(reference_timeout_s=1.0)
    f.add_reference(1.0, NAMES, [0.0, 0.0])
    f.add_reference(1.5, NAMES, [0.5, 0.0])
    run(f, 0.0, 0.9, np.zeros(2))  # already at the first frame: waits for its stamp
    assert f.update(0.9 + DT, np.zeros(2)).q[0] == pytest.approx(0.0)
    run(f, 0.9 + 2 * DT, 1.25 - DT, np.zeros(2))
    assert f.update(1.25, np.zeros(2)).q[0] == pytest.approx(0.25)


def test_command_velocity_is_clamped() -> None:
    f = JointReferenceFollower(NAMES, LOWER, UPPER, max_velocity=np.array([1.0, 1.0]))
    f.add_reference(0.0, NAMES, [0.0, 0.0])
    f.add_reference(0.01, NAMES, [1.0, 1.0])  # 100 rad/s asked
    cmds = run(f, 0.0, 0.2, np.zeros(2))
    q = np.array([c.q for c in cmds])
    assert np.max(np.abs(np.diff(q, axis=0))) <= 1.0 * DT + 1e-12
    assert np.all(np.abs([c.dq for c in cmds]) <= 1.0)


def test_stale_stream_holds_then_ramps_to_a_damped_stop() -> None:
    f = make(reference_timeout_s=0.2, hold_s=0.5, stop_ramp_s=1.0)
    f.add_reference(0.0, NAMES, [0.3, 0.1])
    f.add_reference(0.1, NAMES, [0.4, 0.2])
    run(f, 0.0, 0.3, np.array([0.3, 0.1]))
    assert f.state is FollowerState.TRACKING  # 0.3 - 0.1 = 0.2: not yet past the timeout
    cmd = f.update(0.31, np.zeros(2))
    assert cmd.state is FollowerState.HOLD and cmd.kp_scale == 1.0
    np.testing.assert_allclose(cmd.q, [0.4, 0.2])
    assert f.update(0.8, np.zeros(2)).state is FollowerState.HOLD
    mid = f.update(0.31 + 0.5 + 0.5, np.zeros(2))
    assert mid.state is FollowerState.STOPPING
    assert mid.kp_scale == pytest.approx(0.5)
    assert mid.kd_scale == 1.0
    end = f.update(3.0, np.zeros(2))
    assert end.state is FollowerState.STOPPED and end.kp_scale == 0.0 and end.kd_scale == 1.0
    np.testing.assert_allclose(end.dq, 0.0)


def test_new_sentence_after_stop_ramps_from_the_measured_pose() -> None:
    f = make(reference_timeout_s=0.1, hold_s=0.1, stop_ramp_s=0.1, ramp_in_velocity=1.0)
    f.add_reference(0.0, NAMES, [0.5, 0.0])
    run(f, 0.0, 1.0, np.array([0.5, 0.0]))
    assert f.state is FollowerState.STOPPED
    sagged = np.array([-0.2, 0.0])
    f.add_reference(5.0, NAMES, [0.8, 0.0])
    cmd = f.update(1.0 + DT, sagged)
    assert cmd.state is FollowerState.RAMP_IN
    assert cmd.q[0] == pytest.approx(-0.2 + 1.0 * DT)


def test_gap_longer_than_timeout_starts_a_new_sentence() -> None:
    f = make(reference_timeout_s=0.2, ramp_in_velocity=1.0)
    f.add_reference(0.0, NAMES, [0.0, 0.0])
    f.add_reference(0.1, NAMES, [0.1, 0.0])
    run(f, 0.0, 0.1, np.zeros(2))
    f.add_reference(1.0, NAMES, [1.1, 0.0])  # 0.9 s gap: not interpolated across
    cmd = f.update(0.1 + DT, np.zeros(2))
    assert cmd.state is FollowerState.RAMP_IN


def test_subset_reference_keeps_other_joints() -> None:
    f = make()
    f.add_reference(0.0, NAMES[1:], [0.7])  # elbow unnamed: keeps the measured pose
    f.add_reference(0.1, NAMES[:1], [0.2])  # wrist unnamed: keeps its previous reference
    q0 = np.array([0.3, 0.7])
    run(f, 0.0, 0.3, q0)
    cmd = f.update(0.3 + DT, q0)
    np.testing.assert_allclose(cmd.q, [0.2, 0.7])


@pytest.mark.parametrize(
    ("names", "q", "dq", "stamp", "error", "match"),
    [
        (["nope_joint"], [0.0], None, 0.0, UnknownJointError, "unknown joint 'nope_joint'"),
        (list(NAMES), [0.0, np.nan], None, 0.0, InvalidReferenceError, "non-finite position"),
        (list(NAMES), [0.0], None, 0.0, ShapeMismatchError, "2 names but 1 positions"),
        (list(NAMES), [0.0, 0.0], [1.0], 0.0, ShapeMismatchError, "velocities"),
        (list(NAMES), [0.0, 0.0], [np.inf, 0], 0.0, InvalidReferenceError, "velocity"),
        (list(NAMES), [0.0, 0.0], None, np.nan, InvalidReferenceError, "stamp"),
        ([NAMES[0], NAMES[0]], [0.0, 0.0], None, 0.0, ShapeMismatchError, "repeated"),
    ],
)
def test_bad_references_raise_named_errors(names, q, dq, stamp, error, match) -> None:
    f = make()
    with pytest.raises(error, match=match):
        f.add_reference(stamp, names, q, dq)


def test_non_increasing_stamp_is_rejected() -> None:
    f = make()
    f.add_reference(1.0, NAMES, [0.0, 0.0])
    with pytest.raises(InvalidReferenceError, match="not after the previous"):
        f.add_reference(1.0, NAMES, [0.1, 0.0])


def test_bad_measured_state_raises() -> None:
    f = make()
    with pytest.raises(ShapeMismatchError):
        f.update(0.0, np.zeros(3))
    with pytest.raises(InvalidReferenceError):
        f.update(0.0, np.array([np.nan, 0.0]))


def test_torque_pd_hand_computed_and_saturated() -> None:
    pd = TorquePD(np.array([10.0, 100.0]), np.array([1.0, 2.0]), np.array([5.0, 25.0]))
    tau = pd.compute(
        np.array([0.1, 0.0]),
        np.array([0.5, 0.0]),
        np.array([0.3, 1.0]),
        np.array([0.0, 0.0]),
        tau_ff=np.array([1.0, 0.0]),
    )
    # joint 0: 10*0.2 + 1*(-0.5) + 1 = 2.5 ; joint 1: 100*1 = 100 -> saturated at 25
    np.testing.assert_allclose(tau, [2.5, 25.0])
    tau = pd.compute(np.zeros(2), np.zeros(2), -np.ones(2), np.zeros(2), kp_scale=0.5)
    np.testing.assert_allclose(tau, [-5.0, -25.0])
    assert np.all(np.abs(tau) <= pd.torque_limit)


def test_torque_pd_speed_envelope() -> None:
    """DC-motor envelope: full torque at rest, none left in the direction of motion at the speed
    limit (braking torque instead past it), full braking torque always; inf = the plain clip."""
    pd = TorquePD(np.full(3, 100.0), np.zeros(3), np.full(3, 2.0), np.array([10.0, 10.0, np.inf]))
    q, want = np.zeros(3), np.ones(3)  # the PD asks for +100 N·m: saturates
    tau = pd.compute(q, np.array([0.0, 5.0, 50.0]), want, np.zeros(3))
    np.testing.assert_allclose(tau, [2.0, 1.0, 2.0])  # 2 (1 - 5/10) = 1; no envelope: 2
    tau = pd.compute(q, np.array([10.0, 12.0, 0.0]), want, np.zeros(3))
    np.testing.assert_allclose(tau, [0.0, -0.4, 2.0])  # at / past the limit: 0 / brakes
    tau = pd.compute(q, np.array([5.0, 10.0, 0.0]), -want, np.zeros(3))
    np.testing.assert_allclose(tau, [-2.0, -2.0, -2.0])  # braking: the full limit
    plain = TorquePD(np.full(3, 100.0), np.zeros(3), np.full(3, 2.0))
    np.testing.assert_allclose(plain.compute(q, np.full(3, 50.0), want, np.zeros(3)), 2.0)


def test_torque_pd_speed_guard() -> None:
    """Speed guard at 5 rad/s, gain 0.1: below it the accelerating torque is cut to
    0.1 (5 - |dq|), above it the torque must brake by at least 0.1 (|dq| - 5), never past the
    torque limit; a joint with gain 0 keeps the plain clip."""
    pd = TorquePD(
        np.full(2, 100.0),
        np.zeros(2),
        np.full(2, 2.0),
        guard_speed=np.array([5.0, 5.0]),
        guard_gain=np.array([0.1, 0.0]),
    )
    q, z = np.zeros(2), np.zeros(2)
    ahead, behind = np.ones(2), -np.ones(2)  # the PD asks for +100 / -100 N·m
    np.testing.assert_allclose(pd.compute(q, np.full(2, 4.0), ahead, z), [0.1, 2.0])
    np.testing.assert_allclose(pd.compute(q, np.full(2, 6.0), ahead, z), [-0.1, 2.0])
    np.testing.assert_allclose(pd.compute(q, np.full(2, 80.0), ahead, z), [-2.0, 2.0])
    np.testing.assert_allclose(pd.compute(q, np.full(2, -6.0), behind, z), [0.1, -2.0])
    # braking from +6: at most what would reach -5 (0.1 (-5 - 6)), the other bound of the guard
    np.testing.assert_allclose(pd.compute(q, np.full(2, 6.0), behind, z), [-1.1, -2.0])
    np.testing.assert_allclose(pd.compute(q, z, ahead, z), [0.5, 2.0])  # 0.1 * 5 at rest
    with pytest.raises(ConfigError, match="together"):
        TorquePD(np.ones(1), np.ones(1), np.ones(1), guard_speed=np.ones(1))
    with pytest.raises(ConfigError, match="guard"):
        TorquePD(np.ones(1), np.ones(1), np.ones(1), guard_speed=z[:1], guard_gain=np.ones(1))


def test_torque_pd_default_gains_follow_groups() -> None:
    pd = TorquePD.from_names(
        ["left_elbow_joint", "right_finger3_joint1"], np.array([25.0, 0.6]), kp_scale=2.0
    )
    np.testing.assert_allclose(pd.kp, [2 * 50.0, 2 * 0.6])  # elbow 50, finger joint1 0.6
    np.testing.assert_allclose(pd.kd, [2.0, 0.04])  # elbow 2, finger joint1 0.04 (kd unscaled)
    with pytest.raises(UnknownJointError, match="unknown joint 'tail_joint'"):
        TorquePD.from_names(["tail_joint"], np.array([1.0]))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"reference_timeout_s": -1.0}, "reference_timeout_s"),
        ({"hold_s": float("nan")}, "hold_s"),
        ({"ramp_in_velocity": 0.0}, "ramp_in_velocity"),
    ],
)
def test_bad_follower_config_raises_config_error(kwargs, match) -> None:
    from robostar_sim.exceptions import ConfigError

    with pytest.raises(ConfigError, match=match):
        FollowerConfig(**kwargs)


def test_bad_pd_gains_and_limits_raise_config_error() -> None:
    from robostar_sim.exceptions import ConfigError

    with pytest.raises(ConfigError, match="gains"):
        TorquePD(np.array([-1.0]), np.array([1.0]), np.array([1.0]))
    with pytest.raises(ConfigError, match="torque limits"):
        TorquePD(np.array([1.0]), np.array([1.0]), np.array([0.0]))
    with pytest.raises(ConfigError, match="speed limits"):
        TorquePD(np.array([1.0]), np.array([1.0]), np.array([1.0]), np.array([0.0]))
