"""G1Sim: PD tracking of a step and a sinusoid, torque limits, staleness, warnings, bad input."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robostar_sim.controller import FollowerConfig, FollowerState
from robostar_sim.exceptions import (
    ConfigError,
    InvalidReferenceError,
    ShapeMismatchError,
    UnknownJointError,
)
from robostar_sim.model import SimModelConfig, build_sim_model, default_model_path
from robostar_sim.sim import G1Sim, SimConfig


@pytest.fixture()
def sim(test_sim_model) -> G1Sim:
    return G1Sim(test_sim_model)


@pytest.mark.parametrize(
    "joint",
    [
        "left_elbow_joint",
        "left_shoulder_pitch_joint",
        "right_wrist_pitch_joint",
        "left_finger2_joint1",
    ],
)
def test_pd_tracks_a_step(sim: G1Sim, joint: str) -> None:
    """A 0.5 rad step: overshoot < 25 %, < 2 deg error 0.5 s after it, < 0.5 deg after 1.25 s."""
    fps = 20.0
    ref = np.zeros((30, 1))
    ref[5:] = 0.5
    res = sim.track([joint], ref, fps)
    err = np.degrees(res.executed[:, 0] - 0.5)
    overshoot = err[5:].max()
    assert overshoot < 0.25 * np.degrees(0.5)
    assert abs(err[15]) < 2.0
    assert abs(err[-1]) < 0.5
    assert res.max_torque_ratio <= 1.0


def test_pd_tracks_a_sinusoid_on_every_arm_and_hand_joint(sim: G1Sim) -> None:
    """1 Hz, 0.6 rad peak-to-peak on all 54 arm + hand joints at once, starting at rest
    (q = base + 0.3 (1 - cos 2πt), mirrored for right roll/yaw so no arm enters the torso):
    joint MAE < 2.5 deg, max error < 10 deg."""
    names = [n for n in sim.names if not n.startswith("waist")]
    fps = 20.0
    t = np.arange(60) / fps
    base = np.array([0.1 if "finger" in n else 0.2 for n in names])
    mirror = np.array(
        [-1.0 if n.startswith("right") and ("roll" in n or "yaw" in n) else 1.0 for n in names]
    )
    ref = mirror * (base + 0.3 * (1 - np.cos(2 * np.pi * 1.0 * t))[:, None])
    res = sim.track(names, ref, fps)
    err = np.degrees(np.abs(res.executed - res.reference))
    assert err.mean() < 2.5
    assert err.max() < 10.0
    assert res.executed.shape == ref.shape


def test_torque_never_exceeds_limits_under_aggressive_references(sim: G1Sim) -> None:
    rng = np.random.default_rng(0)
    sm = sim.sim_model
    lo, hi = np.maximum(sm.lower, -2.0), np.minimum(sm.upper, 2.0)
    poses = rng.uniform(lo, hi, size=(20, len(sm.names)))
    sim.reset(dict(zip(sm.names, poses[0], strict=True)))  # start on the first pose: no ramp-in
    for k in range(20):  # a new random pose every 50 ms: far beyond what the motors can follow
        sim.add_reference(0.05 * k, sm.names, poses[k])
    for _ in range(400):
        sim.step()
        assert np.all(np.abs(sim.data.ctrl) <= sm.torque_limit + 1e-12)
        assert np.all(np.abs(sim.data.actuator_force) <= sm.torque_limit + 1e-9)
    assert 0.99 < sim.max_torque_ratio <= 1.0  # it did saturate, and never beyond


def test_stale_references_hold_then_damped_stop(test_sim_model) -> None:
    cfg = SimConfig(follower=FollowerConfig(reference_timeout_s=0.1, hold_s=0.2, stop_ramp_s=0.2))
    sim = G1Sim(test_sim_model, config=cfg)
    i = sim.names.index("left_elbow_joint")
    for k in range(10):
        sim.add_reference(0.02 * k, ["left_elbow_joint"], [0.6])
    states, elbow = [], []
    for _ in range(round(2.5 / sim.control_period)):
        sim.step()
        states.append(sim.state)
        elbow.append(sim.joint_state().position[i])
    order = [FollowerState.RAMP_IN, FollowerState.TRACKING, FollowerState.HOLD]
    order += [FollowerState.STOPPING, FollowerState.STOPPED]
    firsts = [states.index(s) for s in order]  # each phase happens, in this order
    assert firsts == sorted(firsts)
    assert states[-1] is FollowerState.STOPPED
    hold = [e for s, e in zip(states, elbow, strict=True) if s is FollowerState.HOLD]
    assert np.allclose(hold[len(hold) // 2 :], 0.6, atol=np.radians(1.0))  # held the last pose
    # ramp-in: 0.6 rad at 0.5 rad/s takes 1.2 s
    assert firsts[1] * sim.control_period == pytest.approx(1.2, abs=0.01)
    # damped stop: nothing moves fast once stopped
    assert np.max(np.abs(sim.joint_state().velocity)) < 0.2


def test_joint_state_is_named_and_finite(sim: G1Sim) -> None:
    sim.run(0.1)
    js = sim.joint_state()
    assert js.names == sim.names
    assert js.position.shape == js.velocity.shape == js.effort.shape == (len(sim.names),)
    assert np.all(np.isfinite(js.position)) and js.stamp == pytest.approx(0.1)


def _step_under_noise(sim: G1Sim, seconds: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    m, d = sim.model, sim.data
    for _ in range(round(seconds / m.opt.timestep)):
        d.ctrl[:] = rng.uniform(m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
        mujoco.mj_step(m, d)
    for w in range(len(d.warning)):
        assert d.warning[w].number == 0, f"MuJoCo warning {mujoco.mjtWarning(w)}"
    assert np.all(np.isfinite(d.qpos))


def test_noisy_control_raises_no_mujoco_warning_inline_robot(test_sim_model) -> None:
    _step_under_noise(G1Sim(test_sim_model), 1.0, seed=1)


def test_noisy_control_raises_no_mujoco_warning_project_robot() -> None:
    path = default_model_path()
    if not path.exists():
        pytest.skip(f"project robot model not present: {path}")
    _step_under_noise(G1Sim(path), 1.0, seed=2)


def test_control_period_must_be_a_multiple_of_the_timestep(test_robot_xml) -> None:
    spec = mujoco.MjSpec.from_string(test_robot_xml)
    model = build_sim_model(spec, config=SimModelConfig(timestep=0.003))
    with pytest.raises(ConfigError, match="not a multiple"):
        G1Sim(model)


def test_track_rejects_bad_input(sim: G1Sim) -> None:
    with pytest.raises(ShapeMismatchError):
        sim.track(["left_elbow_joint"], np.zeros((5, 2)), 20.0)
    with pytest.raises(InvalidReferenceError):
        sim.track(["left_elbow_joint"], np.full((5, 1), np.nan), 20.0)
    with pytest.raises(InvalidReferenceError):
        sim.track(["left_elbow_joint"], np.zeros((5, 1)), 0.0)
    with pytest.raises(ShapeMismatchError, match="velocities"):
        sim.track(["left_elbow_joint"], np.zeros((5, 1)), 20.0, np.zeros((4, 1)))
    with pytest.raises(UnknownJointError):
        sim.track(["nose_joint"], np.zeros((5, 1)), 20.0)
    with pytest.raises(UnknownJointError):
        sim.reset({"nose_joint": 0.0})


def test_evaluate_scores_the_executed_trajectory(sim: G1Sim) -> None:
    names = ["left_elbow_joint", "right_elbow_joint", "left_wrist_pitch_joint"]
    t = np.arange(30) / 20.0
    ref = 0.3 + 0.2 * np.sin(2 * np.pi * 0.5 * t)[:, None] * np.ones(3)
    metrics, result = sim.evaluate(names, ref, 20.0)
    assert metrics.frames == 30
    expected = np.degrees(np.abs(result.executed - result.reference)).mean()
    assert metrics.joint_mae_deg == pytest.approx(expected)
    assert 0 < metrics.wrist_cm < 2.0 and metrics.elbow_cm < 0.5  # elbows only move by waist


def test_acceleration_feedforward_removes_most_of_the_tracking_lag() -> None:
    """1.5 Hz, 0.6 rad peak-to-peak on the seven left-arm joints with their velocities: with the
    inverse-dynamics feed-forward M(q) q̈* the PD only corrects the model's errors (measured:
    mean error 0.4 vs 3.5 deg, max 2.6 vs 15 deg)."""
    path = default_model_path()
    if not path.exists():
        pytest.skip(f"project robot model not present: {path}")
    model = build_sim_model(path)
    errors = {}
    for ff in (True, False):
        sim = G1Sim(model, config=SimConfig(acceleration_feedforward=ff))
        names = [n for n in sim.names if n.startswith("left_") and "finger" not in n]
        fps = 24.0
        t = np.arange(72) / fps
        ref = 0.2 + 0.3 * (1 - np.cos(2 * np.pi * 1.5 * t))[:, None] * np.ones(len(names))
        res = sim.track(names, ref, fps, np.gradient(ref, 1 / fps, axis=0))
        errors[ff] = np.degrees(np.abs(res.executed - res.reference))
    assert errors[True].mean() < 0.25 * errors[False].mean()
    assert errors[True].max() < 5.0


def test_feedforward_compensates_the_fingers_joint_damping() -> None:
    """A soft finger servo (kp 0.3) against the model's 0.005 N·m·s/rad of joint damping lags
    D·v/kp behind a moving reference unless the feed-forward includes D·q̇*: 1 Hz, 0.5 rad
    amplitude on the right hand's distal joints (measured: mean error 0.07 vs 1.8 deg)."""
    path = default_model_path()
    if not path.exists():
        pytest.skip(f"project robot model not present: {path}")
    model = build_sim_model(path)
    names = [n for n in model.names if n.startswith("right_finger") and n.endswith("joint3")]
    fps = 24.0
    t = np.arange(48) / fps
    ref = 0.6 + 0.5 * np.sin(2 * np.pi * t)[:, None] * np.ones(len(names))
    vel = np.gradient(ref, 1 / fps, axis=0)
    errors = {}
    for compensate in (True, False):
        sim = G1Sim(model)
        if not compensate:
            sim._d_ff[:] = 0.0  # the inertial feed-forward alone
        res = sim.track(names, ref, fps, vel)
        errors[compensate] = np.degrees(np.abs(res.executed - res.reference)).mean()
    assert errors[True] < 0.2 * errors[False]


def test_the_motor_envelope_is_on_the_finger_motors_only() -> None:
    path = default_model_path()
    if not path.exists():
        pytest.skip(f"project robot model not present: {path}")
    sim = G1Sim(build_sim_model(path))
    fingers = np.array(["finger" in n for n in sim.names])
    from robostar_core.robot import limit_vector

    np.testing.assert_allclose(
        sim.pd.inv_speed[fingers], 1.0 / limit_vector(list(sim.names), "velocity")[fingers]
    )
    assert np.all(sim.pd.inv_speed[~fingers] == 0.0)  # G1 joints: the plain torque clip
    off = G1Sim(build_sim_model(path), config=SimConfig(motor_speed_limit=False))
    assert np.all(off.pd.inv_speed == 0.0)


def test_the_speed_guard_brakes_a_finger_a_push_drives_past_its_rating() -> None:
    """A finger flexing at its command velocity, pushed on by 0.1 N·m (half its torque limit, as
    a contact with the thumb would) for 80 ms: the motor envelope alone lets it run past its
    vendor velocity; the guard (default 0.9) brakes it back below."""
    path = default_model_path()
    if not path.exists():
        pytest.skip(f"project robot model not present: {path}")
    from robostar_core.robot import limit_vector

    model = build_sim_model(path)
    names = list(model.names)
    j = names.index("right_finger2_joint3")
    vendor = limit_vector(names, "velocity")[j]
    command = limit_vector(names, "command_velocity")[j]
    fps = 50.0
    t = np.arange(50) / fps
    ref = np.zeros((len(t), len(names)))
    lo, hi = model.lower[j] + 0.05, model.upper[j] - 0.05
    ref[:, j] = np.clip(lo + command * (t - 0.1), lo, hi)
    vel = np.gradient(ref, 1 / fps, axis=0)
    peaks = {}
    for guard in (0.0, 0.9):
        sim = G1Sim(model, config=SimConfig(speed_guard=guard))
        sim.reset(dict(zip(names, ref[0], strict=True)))
        for k in range(len(t)):
            sim.add_reference(t[k], names, ref[k], vel[k])
        dof = model.dof_adr[j]
        peak = 0.0
        while sim.time < t[-1]:
            sim.data.qfrc_applied[dof] = 0.1 if 0.12 <= sim.time < 0.2 else 0.0
            sim.step()
            peak = max(peak, abs(float(sim.data.qvel[dof])) / vendor)
        peaks[guard] = peak
    assert peaks[0.0] > 1.05
    assert peaks[0.9] < 0.97
    with pytest.raises(ConfigError, match="speed_guard"):
        SimConfig(speed_guard=1.5)
