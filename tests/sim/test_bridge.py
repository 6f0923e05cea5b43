"""G1Bridge without DDS: wired by function calls to a FakeG1, on simulated time."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_sim.bridge import BridgeConfig, BridgeState, G1Bridge
from robostar_sim.controller import FollowerConfig
from robostar_sim.exceptions import BridgeError
from robostar_sim.fake_robot import FakeG1, FakeG1Config
from robostar_sim.g1_motors import ARM_SDK_WEIGHT_SLOT, G1_MOTOR_NAMES, motor_index
from robostar_sim.model import GravityModel
from robostar_sim.unitree_hg import LowCmd_, lowcmd_crc

DT = 0.002


def make_bridge(
    sim_model, sent: list, hands: list | None = None, *, gravity=None, **cfg
) -> G1Bridge:
    config = BridgeConfig(**{"armed": True, "ramp_in_s": 0.2, **cfg})
    sink = None if hands is None else (lambda side, n, q: hands.append((side, n, q.copy())))
    return G1Bridge(
        sim_model.names,
        sim_model.lower,
        sim_model.upper,
        sim_model.torque_limit,
        config=config,
        write_lowcmd=sent.append,
        hand_sink=sink,
        gravity=gravity,
    )


WUJI = [f"finger{f}_joint{j}" for f in range(1, 6) for j in range(1, 5)]


def wuji_state(bridge: G1Bridge, q: float = 0.3, sides=("left", "right")) -> None:
    """Both Wuji drivers report every joint at ``q`` [rad] (names without the side)."""
    for side in sides:
        bridge.on_hand_state(side, WUJI, [q] * len(WUJI))


def run(bridge: G1Bridge, fake: FakeG1, t0: float, seconds: float, *, state: bool = True):
    """Closed loop on simulated time: fake physics -> LowState_ -> bridge -> LowCmd_ -> fake."""
    t = t0
    for _ in range(round(seconds / DT)):
        fake.step(t)
        if state:
            bridge.on_lowstate(fake.lowstate(), t)
        out = bridge.step(t)
        if out.sent and out.lowcmd is not None:
            deliver = fake.on_arm_sdk if bridge.config.mode == "arm_sdk" else fake.on_lowcmd
            deliver(out.lowcmd, t)
        t += DT
    return t


def test_dry_run_computes_but_sends_nothing(test_sim_model) -> None:
    sent, hands = [], []
    bridge = make_bridge(test_sim_model, sent, hands, armed=False)
    fake = FakeG1(test_sim_model)
    bridge.add_reference(0.0, ["left_elbow_joint", "left_finger2_joint1"], [0.5, 0.5])
    t = run(bridge, fake, 0.0, 0.3)
    out = bridge.step(t)
    assert out.lowcmd is not None and not out.sent
    assert sent == [] and hands == []
    assert bridge.state is BridgeState.RUNNING
    assert fake.accepted == 0


def test_nothing_is_sent_before_the_first_state(test_sim_model) -> None:
    sent = []
    bridge = make_bridge(test_sim_model, sent)
    out = bridge.step(0.0)
    assert out.lowcmd is None and not out.sent and sent == []
    assert bridge.state is BridgeState.WAITING_FOR_STATE


def test_commands_echo_mode_machine_carry_crc_and_ramp_the_blend_weight(test_sim_model) -> None:
    sent = []
    bridge = make_bridge(test_sim_model, sent, ramp_in_s=0.2)
    fake = FakeG1(test_sim_model, config=FakeG1Config(mode_machine=9))
    run(bridge, fake, 0.0, 0.3)
    assert all(c.mode_machine == 9 and c.crc == lowcmd_crc(c) for c in sent)
    assert fake.accepted == len(sent) and fake.rejected_crc == fake.rejected_mode_machine == 0
    weights = np.array([c.motor_cmd[ARM_SDK_WEIGHT_SLOT].q for c in sent])
    assert weights[0] == pytest.approx(0.0)
    assert np.all(np.diff(weights) >= -1e-7) and weights[-1] == pytest.approx(1.0)
    i = round(0.1 / DT)
    assert weights[i] == pytest.approx(0.5, abs=0.02)
    legs = [motor_index(n) for n in G1_MOTOR_NAMES[:12]]
    assert all(c.motor_cmd[m].mode == 0 for c in sent for m in legs)  # arm_sdk: legs untouched
    elbow = sent[-1].motor_cmd[motor_index("left_elbow_joint")]
    assert elbow.mode == 1 and elbow.kp > 0 and elbow.kd > 0


def test_closed_loop_tracks_a_reference_and_hands_get_commands(test_sim_model) -> None:
    sent, hands = [], []
    body = [n for n in test_sim_model.names if "finger" not in n]
    gravity = GravityModel(test_sim_model, body).torque  # the vendor's kp 60 sags without it
    bridge = make_bridge(test_sim_model, sent, hands, hand_rate_hz=100.0, gravity=gravity)
    wuji_state(bridge, 0.3)
    fake = FakeG1(test_sim_model)
    t = run(bridge, fake, 0.0, 0.3)  # ramp in, holding the measured pose
    names = ["left_elbow_joint", "right_shoulder_pitch_joint", "left_finger2_joint1"]
    for k in range(150):  # 3 s of references: still tracking when measured
        bridge.add_reference(t + 0.02 * k, names, [0.6, -0.4, 0.8])
    run(bridge, fake, t, 3.0)
    js = bridge.joint_state()
    got = dict(zip(js.names, js.position, strict=True))
    assert got["left_elbow_joint"] == pytest.approx(0.6, abs=np.radians(4))
    assert got["right_shoulder_pitch_joint"] == pytest.approx(-0.4, abs=np.radians(4))
    assert fake.joint_position("left_elbow_joint") == pytest.approx(0.6, abs=np.radians(4))
    # hand commands: 100 Hz, all 20 joints, names without the side; the first at the measured
    # pose (not 0), the last at the reference
    left = [h for h in hands if h[0] == "left"]
    assert len(left) == pytest.approx(3.3 * 100, rel=0.05)
    assert all(h[1] == WUJI for h in left)
    np.testing.assert_allclose(left[0][2], 0.3)
    assert left[-1][2][WUJI.index("finger2_joint1")] == pytest.approx(0.8)


def test_no_hand_command_before_that_hands_state(test_sim_model) -> None:
    """The Wuji driver zeroes what a command leaves out and starts at its measured pose: the
    bridge sends a hand nothing until that hand's full state arrived, then starts from it."""
    sent, hands = [], []
    bridge = make_bridge(test_sim_model, sent, hands, hand_rate_hz=100.0)
    fake = FakeG1(test_sim_model)
    t = run(bridge, fake, 0.0, 0.3)
    for k in range(20):
        bridge.add_reference(t + 0.02 * k, ["left_finger1_joint2"], [0.9])
    t = run(bridge, fake, t, 0.2)
    assert sent and hands == []  # the body runs, the hands wait
    assert not any("finger" in n for n in bridge.joint_state().names)  # nothing unmeasured reported
    bridge.on_hand_state("left", WUJI[:10], [0.2] * 10)  # half a hand: still nothing
    t = run(bridge, fake, t, 0.1)
    assert hands == [] and not bridge.hand_ready("left")
    bridge.on_hand_state("left", WUJI[10:], [0.2] * 10)
    run(bridge, fake, t, 0.1)
    assert bridge.hand_ready("left") and not bridge.hand_ready("right")
    assert {h[0] for h in hands} == {"left"}
    first = hands[0][2]  # from the measured 0.2 towards the 0.9 reference, velocity-limited
    assert first[WUJI.index("finger1_joint1")] == pytest.approx(0.2)
    assert 0.2 <= first[WUJI.index("finger1_joint2")] < 0.9


def test_a_partial_hand_is_refused(test_sim_model) -> None:
    names = ["left_elbow_joint", "left_finger1_joint1", "left_finger1_joint2"]
    with pytest.raises(BridgeError, match="must name all of them"):
        G1Bridge(names, np.zeros(3), np.ones(3), np.ones(3))


@pytest.mark.parametrize(
    ("field", "value", "reason"),
    [("motorstate", 0x10, "error 0x10 (chip overheating)"), ("temperature", [85, 40], "85 °C")],
)
def test_a_motor_fault_damps_to_a_stop(test_sim_model, field, value, reason) -> None:
    sent = []
    bridge = make_bridge(test_sim_model, sent, ramp_in_s=0.2, motor_temperature_limit_c=80.0)
    fake = FakeG1(test_sim_model)
    t = run(bridge, fake, 0.0, 0.3)
    assert bridge.state is BridgeState.RUNNING
    fake.inject_fault("left_elbow_joint", **{field: value})
    run(bridge, fake, t, 0.1)
    assert bridge.state is BridgeState.ESTOP
    assert "left_elbow_joint" in bridge.estop_reason and reason in bridge.estop_reason
    elbow = sent[-1].motor_cmd[motor_index("left_elbow_joint")]
    assert elbow.kp == 0.0 and elbow.kd > 0  # damping only


def test_a_fault_of_a_motor_the_bridge_does_not_command_is_not_its_business(
    test_sim_model,
) -> None:
    bridge = make_bridge(test_sim_model, [])
    fake = FakeG1(test_sim_model)
    t = run(bridge, fake, 0.0, 0.1)
    fake.inject_fault("left_knee_joint", motorstate=0x1)  # a leg: Unitree's controller's motor
    run(bridge, fake, t, 0.1)
    assert bridge.state is BridgeState.RUNNING


@pytest.mark.parametrize("mode", ["arm_sdk", "lowcmd"])
def test_waist_locked_commands_leave_waist_roll_and_pitch_untouched(test_sim_model, mode) -> None:
    sent = []
    names = [n for n in test_sim_model.names if n not in ("waist_roll_joint", "waist_pitch_joint")]
    if mode == "arm_sdk":
        names = [n for n in names if "hip" not in n and "knee" not in n and "ankle" not in n]
    idx = [test_sim_model.index(n) for n in names]
    bridge = G1Bridge(
        names, test_sim_model.lower[idx], test_sim_model.upper[idx],
        test_sim_model.torque_limit[idx], write_lowcmd=sent.append,
        config=BridgeConfig(armed=True, mode=mode, ramp_in_s=0.1, waist_locked=True),
    )  # fmt: skip
    fake = FakeG1(test_sim_model)
    run(bridge, fake, 0.0, 0.2)
    locked = [motor_index("waist_roll_joint"), motor_index("waist_pitch_joint")]
    assert sent and all(c.motor_cmd[m].mode == 0 and c.motor_cmd[m].kp == 0.0
                        for c in sent for m in locked)  # fmt: skip
    assert sent[-1].motor_cmd[motor_index("waist_yaw_joint")].mode == 1
    with pytest.raises(BridgeError, match="waist-locked"):
        G1Bridge(["waist_roll_joint"], np.zeros(1), np.ones(1), np.ones(1),
                 config=BridgeConfig(waist_locked=True))  # fmt: skip


def test_gains_are_the_vendor_examples(test_sim_model) -> None:
    """arm_sdk: kp 60 / kd 1.5 on every joint; lowcmd: Unitree's low-level example table."""
    sent = []
    run(make_bridge(test_sim_model, sent, ramp_in_s=0.01), FakeG1(test_sim_model), 0.0, 0.05)
    for name in ("waist_yaw_joint", "left_shoulder_pitch_joint", "right_wrist_yaw_joint"):
        m = sent[-1].motor_cmd[motor_index(name)]
        assert (m.kp, m.kd) == (pytest.approx(60.0), pytest.approx(1.5))
    sent = []
    run(make_bridge(test_sim_model, sent, mode="lowcmd", ramp_in_s=0.01),
        FakeG1(test_sim_model), 0.0, 0.05)  # fmt: skip
    expect = {"left_knee_joint": (100, 2), "waist_roll_joint": (40, 1), "left_elbow_joint": (40, 1),
              "left_hip_pitch_joint": (60, 1), "right_ankle_roll_joint": (40, 1)}  # fmt: skip
    for name, (kp, kd) in expect.items():
        m = sent[-1].motor_cmd[motor_index(name)]
        assert (m.kp, m.kd) == (pytest.approx(kp), pytest.approx(kd)), name


def test_gravity_feed_forward_reduces_the_sag(test_sim_model) -> None:
    errors = []
    body = [n for n in test_sim_model.names if "finger" not in n]
    for use_gravity in (False, True):
        sent = []
        config = BridgeConfig(armed=True, ramp_in_s=0.2)
        g = GravityModel(test_sim_model, body).torque if use_gravity else None
        bridge = G1Bridge(
            test_sim_model.names,
            test_sim_model.lower,
            test_sim_model.upper,
            test_sim_model.torque_limit,
            config=config,
            write_lowcmd=sent.append,
            gravity=g,
        )
        fake = FakeG1(test_sim_model)
        t = run(bridge, fake, 0.0, 0.3)
        for k in range(40):
            bridge.add_reference(t + 0.02 * k, ["left_shoulder_roll_joint"], [1.2])  # arm sideways
        run(bridge, fake, t, 3.5)
        errors.append(abs(fake.joint_position("left_shoulder_roll_joint") - 1.2))
    assert errors[1] < 0.3 * errors[0]
    assert errors[1] < np.radians(0.5)


def test_stale_state_latches_estop_with_damping_and_blend_fade(test_sim_model) -> None:
    sent = []
    bridge = make_bridge(test_sim_model, sent, state_timeout_s=0.05, ramp_in_s=0.2)
    fake = FakeG1(test_sim_model)
    t = run(bridge, fake, 0.0, 0.4)
    n_before = len(sent)
    t = run(bridge, fake, t, 0.4, state=False)  # the robot goes silent
    assert bridge.state is BridgeState.ESTOP
    assert bridge.estop_reason.startswith("no valid rt/lowstate")
    after = sent[n_before + round(0.06 / DT) :]
    elbow = motor_index("left_elbow_joint")
    assert all(c.motor_cmd[elbow].kp == 0.0 and c.motor_cmd[elbow].kd > 0 for c in after)
    weights = [c.motor_cmd[ARM_SDK_WEIGHT_SLOT].q for c in after]
    assert weights[0] > 0.5 and weights[-1] == pytest.approx(0.0)
    run(bridge, fake, t, 0.1)  # state is back: still latched
    assert bridge.state is BridgeState.ESTOP
    bridge.reset_estop()
    run(bridge, fake, t + 0.1, 0.1)
    assert bridge.state is BridgeState.RUNNING


def test_stale_references_ramp_to_a_damped_stop_and_hand_the_arms_back(test_sim_model) -> None:
    sent = []
    follower = FollowerConfig(reference_timeout_s=0.05, hold_s=0.1, stop_ramp_s=0.1)
    bridge = make_bridge(test_sim_model, sent, follower=follower, ramp_in_s=0.2)
    fake = FakeG1(test_sim_model)
    t = run(bridge, fake, 0.0, 0.3)
    assert sent[-1].motor_cmd[ARM_SDK_WEIGHT_SLOT].q == pytest.approx(1.0)
    bridge.add_reference(t, ["left_elbow_joint"], [0.0])
    t = run(bridge, fake, t, 1.0)
    elbow = sent[-1].motor_cmd[motor_index("left_elbow_joint")]
    assert elbow.kp == 0.0 and elbow.kd > 0.0  # damping only
    assert bridge.state is BridgeState.RUNNING  # the bridge itself is fine
    assert sent[-1].motor_cmd[ARM_SDK_WEIGHT_SLOT].q == pytest.approx(0.0)  # arms handed back
    bridge.add_reference(t, ["left_elbow_joint"], [0.1])  # the next sentence blends back in
    run(bridge, fake, t, 0.1)
    assert 0.3 < sent[-1].motor_cmd[ARM_SDK_WEIGHT_SLOT].q < 0.7
    assert sent[-1].motor_cmd[motor_index("left_elbow_joint")].kp > 0


def test_every_command_respects_the_torque_limit(test_sim_model) -> None:
    sent = []
    bridge = make_bridge(test_sim_model, sent, ramp_in_s=0.01)
    fake = FakeG1(test_sim_model)
    t = run(bridge, fake, 0.0, 0.05)
    rng = np.random.default_rng(3)
    body = [n for n in test_sim_model.names if "finger" not in n]
    idx = [test_sim_model.index(n) for n in body]
    for k in range(20):  # wild references: only the follower's ramp and clamps keep them sane
        q = rng.uniform(test_sim_model.lower[idx], test_sim_model.upper[idx])
        bridge.add_reference(t + 0.05 * k, body, q)
    states: list = []
    for _ in range(400):
        fake.step(t)
        state = fake.lowstate()
        bridge.on_lowstate(state, t)
        out = bridge.step(t)
        fake.on_arm_sdk(out.lowcmd, t)
        states.append((state, out.lowcmd))
        t += DT
    for state, cmd in states:
        for name in body:
            i, m = motor_index(name), cmd.motor_cmd[motor_index(name)]
            s = state.motor_state[i]
            tau = m.tau + m.kp * (m.q - s.q) + m.kd * (m.dq - s.dq)
            limit = test_sim_model.torque_limit[test_sim_model.index(name)]
            assert abs(tau) <= limit * (1 + 1e-4) + 1e-4


def test_lowcmd_mode_holds_unnamed_motors_and_ramps_gains(test_sim_model) -> None:
    sent = []
    bridge = make_bridge(test_sim_model, sent, mode="lowcmd", ramp_in_s=0.2)
    fake = FakeG1(test_sim_model)
    run(bridge, fake, 0.0, 0.3)
    knee = motor_index("left_knee_joint")
    assert all(c.motor_cmd[knee].mode == 1 for c in sent)
    kps = [c.motor_cmd[motor_index("left_elbow_joint")].kp for c in sent]
    assert kps[0] == pytest.approx(0.0) and kps[-1] > 0 and kps[round(0.1 / DT)] < kps[-1]
    assert all(c.motor_cmd[ARM_SDK_WEIGHT_SLOT].q == 0.0 for c in sent)


def test_bad_state_crc_is_dropped(test_sim_model) -> None:
    bridge = make_bridge(test_sim_model, [])
    state = FakeG1(test_sim_model).lowstate()
    state.crc ^= 1
    assert not bridge.on_lowstate(state, 0.0)
    assert bridge.rejected_states == 1 and bridge.mode_machine is None
    lenient = make_bridge(test_sim_model, [], verify_state_crc=False)
    assert lenient.on_lowstate(state, 0.0) and lenient.mode_machine == 5


def test_fake_ignores_bad_lowcmd_and_takes_arm_sdk_as_the_vendor_example_sends_it(
    test_sim_model,
) -> None:
    fake = FakeG1(test_sim_model, config=FakeG1Config(mode_machine=5, motion_mode="ai"))
    cmd = LowCmd_()
    cmd.mode_machine = 5
    cmd.crc = lowcmd_crc(cmd) ^ 0x1
    assert not fake.on_lowcmd(cmd, 0.0)
    cmd.mode_machine = 4
    cmd.crc = lowcmd_crc(cmd)
    assert not fake.on_lowcmd(cmd, 0.0)
    assert fake.rejected_crc == 1 and fake.rejected_mode_machine == 1 and fake.accepted == 0
    cmd.mode_machine = 5
    cmd.crc = lowcmd_crc(cmd)
    assert not fake.on_lowcmd(cmd, 0.0) and fake.rejected_mode_active == 1  # "ai" still runs
    fake.motion_mode = ""
    assert fake.on_lowcmd(cmd, 0.0) and fake.accepted == 1
    bare = LowCmd_()  # Unitree's arm_sdk example: no CRC, no mode_machine
    assert fake.on_arm_sdk(bare, 0.0) and fake.accepted == 2


def test_joint_sets_and_config_are_validated(test_sim_model) -> None:
    with pytest.raises(BridgeError, match="left_knee_joint"):
        G1Bridge(["left_knee_joint"], np.zeros(1), np.ones(1), np.ones(1))
    G1Bridge(["left_knee_joint"], np.zeros(1), np.ones(1), np.ones(1),
             config=BridgeConfig(mode="lowcmd"))  # fmt: skip
    with pytest.raises(BridgeError, match="tail_joint"):
        G1Bridge(["tail_joint"], np.zeros(1), np.ones(1), np.ones(1))
    with pytest.raises(BridgeError, match="mode"):
        BridgeConfig(mode="walk")
    with pytest.raises(BridgeError, match="state_timeout_s"):
        BridgeConfig(state_timeout_s=0.0)


def test_exception_in_the_loop_latches_estop_and_keeps_damping(test_sim_model, dds_domain) -> None:
    """BridgeLoop.run against an in-process FakeG1 on a private DDS domain; the hand sink
    raises: the loop must survive, latch the e-stop and keep sending damping commands."""
    import threading

    from robostar_sim.bridge_loop import BridgeLoop
    from robostar_sim.dds import DdsParticipant

    def broken_sink(side, names, q):
        raise OSError("hand driver gone")

    fake = FakeG1(test_sim_model)
    stop = threading.Event()
    robot_side = DdsParticipant(dds_domain, network_interface="lo")
    server = threading.Thread(
        target=fake.serve,
        args=(robot_side,),
        kwargs={"stop": stop, "state_every": 2},
        daemon=True,
    )
    server.start()
    bridge = make_bridge(test_sim_model, [], hand_rate_hz=100.0, control_rate_hz=250.0)
    wuji_state(bridge)
    bridge_side = DdsParticipant(dds_domain, network_interface="lo")
    loop = BridgeLoop(bridge, bridge_side, hand_sink=broken_sink)
    try:
        loop.run(duration_s=3.0)
    finally:
        stop.set()
        server.join(timeout=5)
        bridge_side.close()
        robot_side.close()
    assert isinstance(loop.error, OSError)
    assert bridge.state is BridgeState.ESTOP and "hand driver gone" in bridge.estop_reason
    assert fake.accepted > 10  # commands kept flowing after the error (damping)


def test_hand_state_is_taken_by_name_with_or_without_side(test_sim_model) -> None:
    bridge = make_bridge(test_sim_model, [])
    assert not bridge.has_state
    wuji_state(bridge, 0.1, sides=("left",))
    bridge.on_hand_state("left", ["finger2_joint1", "left_finger3_joint1", "nope"], [0.3, 0.4, 9])
    js = bridge.joint_state()
    names, q = js.names, js.position
    assert q[names.index("left_finger2_joint1")] == pytest.approx(0.3)
    assert q[names.index("left_finger3_joint1")] == pytest.approx(0.4)
    bridge.on_lowstate(FakeG1(test_sim_model).lowstate(), 0.0)
    assert bridge.has_state
