"""The compiled tracking tick gives the numpy follower + PD's torques, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from robostar_sim import tick
from robostar_sim.controller import FollowerConfig, FollowerState
from robostar_sim.model import default_model_path
from robostar_sim.sim import G1Sim, SimConfig

pytestmark = pytest.mark.skipif(not tick.AVAILABLE, reason="numba (the 'fast' extra) missing")


def _scenario(sim: G1Sim, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, list]:
    """Two sentences (the first with velocities, the second naming a subset of the joints and
    arriving after a gap), then a stale stream: every follower state and both interpolants."""
    n = len(sim.names)
    lo, hi = sim.sim_model.lower, sim.sim_model.upper
    fps = 25.0
    base = np.clip(rng.normal(0.0, 0.2, n), lo, hi)  # short ramp-ins (0.5 rad/s)
    for i in range(30):  # sentence 1, with velocities; some entries outside the limits
        q = base + 0.3 * np.sin(0.4 * i + np.arange(n))
        sim.add_reference(0.1 + i / fps, sim.names, q, 0.4 * np.cos(0.4 * i + np.arange(n)))
    subset = list(sim.names[::3])
    for i in range(20):  # sentence 2 after a 0.5 s gap, a third of the joints, positions only
        q = np.clip(base[::3] + rng.normal(0.0, 0.1, len(subset)), lo[::3], hi[::3])
        sim.add_reference(0.1 + 30 / fps + 0.5 + i / fps, subset, q)
    taus, qs, states = [], [], []
    for _ in range(round(6.0 / sim.control_period)):  # ends stale -> hold -> stop
        sim.step()
        taus.append(sim.data.ctrl.copy())
        qs.append(sim.data.qpos.copy())
        states.append(sim.state)
    return np.asarray(taus), np.asarray(qs), states


@pytest.mark.parametrize(
    ("gravity_compensation", "speed_guard"), [(True, 0.9), (False, 0.9), (True, 0.2)]
)
def test_compiled_tick_is_bit_identical_to_numpy(
    test_sim_model, gravity_compensation, speed_guard
) -> None:
    """(A speed guard at 0.2 of the fingers' vendor velocity is met in the scenario.)"""
    cfg = SimConfig(
        gravity_compensation=gravity_compensation,
        speed_guard=speed_guard,
        follower=FollowerConfig(reference_timeout_s=0.2, hold_s=0.3, stop_ramp_s=0.3),
    )
    runs = {}
    for compiled in (True, False):
        sim = G1Sim(test_sim_model, config=dataclasses.replace(cfg, compiled_tick=compiled))
        calls: list[float] = []
        update = sim.follower.update
        sim.follower.update = lambda now, q, _u=update, _c=calls: _c.append(now) or _u(now, q)
        runs[compiled] = (*_scenario(sim, np.random.default_rng(0)), len(calls), sim)
    tau_c, q_c, states_c, n_update_c, sim_c = runs[True]
    tau_n, q_n, states_n, n_update_n, sim_n = runs[False]
    assert states_c == states_n
    for state in FollowerState:
        if state is not FollowerState.IDLE:
            assert state in states_c  # the scenario visits every state
    assert np.array_equal(tau_c, tau_n)
    assert np.array_equal(q_c, q_n)
    assert sim_c.max_torque_ratio == sim_n.max_torque_ratio
    # the compiled path did run: numpy `update` served only the periods outside TRACKING
    n_tracking = states_c.count(FollowerState.TRACKING)
    assert n_update_n == len(states_n)
    assert n_update_c <= len(states_c) - n_tracking + 2


def test_compiled_tick_on_the_project_robot_tracks_like_numpy() -> None:
    path = default_model_path()
    if not path.exists():
        pytest.skip(f"project robot model not present: {path}")
    results = []
    for compiled in (True, False):
        sim = G1Sim(path, config=SimConfig(compiled_tick=compiled))
        t = np.arange(40) / 20.0
        ref = 0.3 * np.sin(2 * np.pi * 0.5 * t[:, None] + np.arange(len(sim.names)))
        results.append(sim.track(sim.names, ref, 20.0))
    assert np.array_equal(results[0].executed, results[1].executed)
    assert results[0].max_torque_ratio == results[1].max_torque_ratio


def test_tick_refuses_a_non_finite_state_and_changes_nothing() -> None:
    n = 4
    z = np.zeros(n)
    ones = np.ones(n)
    q_cmd = np.full(n, 0.25)
    tau = np.full(n, 7.0)
    q = np.array([0.0, np.nan, 0.0, 0.0])
    ratio = tick.tracking_tick(
        0.5, 0.04, ones, z, z, z, True, ones, q_cmd, -ones, ones, ones, q, z, z, z, ones, ones,
        ones, ones, z, z, z, tau,
    )  # fmt: skip
    assert ratio == -1.0
    assert np.all(q_cmd == 0.25) and np.all(tau == 7.0)


def test_tick_formula_on_one_joint() -> None:
    """Linear segment half way, velocity limit active, then the joint limit, then saturation."""
    one = np.ones(1)
    q_cmd = np.array([0.0])
    tau = np.zeros(1)
    # q* = 0 + 0.5 * 1.0 = 0.5, step limit 0.1 -> 0.1, upper 0.08 -> 0.08; dq* = 1/0.04 = 25 -> 2
    ratio = tick.tracking_tick(
        0.5, 0.04, np.zeros(1), one, np.zeros(1), np.zeros(1), True, 0.1 * one, q_cmd,
        -one, 0.08 * one, 2.0 * one, np.zeros(1), np.zeros(1), 0.5 * one, np.zeros(1),
        10.0 * one, 0.5 * one, 3.0 * one, one / 3.0, np.zeros(1), np.zeros(1), np.zeros(1), tau,
    )  # fmt: skip
    assert q_cmd[0] == pytest.approx(0.08)
    # tau = 10 * 0.08 + 0.5 * 2 + 0.5 = 2.3 (inside 3)
    assert tau[0] == pytest.approx(2.3)
    assert ratio == pytest.approx(2.3 / 3.0)


def test_tick_applies_the_motor_speed_envelope() -> None:
    """Moving at half the motor's speed limit leaves half the torque in the direction of motion
    (the numpy TorquePD's envelope, same formula)."""
    one, z = np.ones(1), np.zeros(1)
    tau = np.zeros(1)
    # q* = 1 far ahead: kp 10 asks for 10 N·m; limit 3; dq = 5 at v_m = 10 -> 3 (1 - 0.5) = 1.5
    tick.tracking_tick(
        0.0, 0.04, one, z, z, z, False, one, z.copy(), -2 * one, 2 * one, 100 * one, z,
        5.0 * one, z, z, 10.0 * one, z, 3.0 * one, one / 3.0, 0.1 * one, z, z, tau,
    )  # fmt: skip
    assert tau[0] == pytest.approx(1.5)


def test_tick_applies_the_speed_guard() -> None:
    """Past the guard the torque must brake (the numpy TorquePD's guard, same formula)."""
    one, z = np.ones(1), np.zeros(1)
    tau = np.zeros(1)
    # kp 10 asks for +10 N·m, limit 3; dq 6 past the 5 rad/s guard, gain 0.5 -> -0.5
    tick.tracking_tick(
        0.0, 0.04, one, z, z, z, False, one, z.copy(), -2 * one, 2 * one, 100 * one, z,
        6.0 * one, z, z, 10.0 * one, z, 3.0 * one, one / 3.0, z, 5.0 * one, 0.5 * one, tau,
    )  # fmt: skip
    assert tau[0] == pytest.approx(-0.5)
