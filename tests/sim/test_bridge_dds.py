"""Bridge <-> fake robot over real DDS on localhost (the fake runs as its own process)."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from robostar_sim.bridge import BridgeConfig, BridgeState, G1Bridge
from robostar_sim.bridge_loop import BridgeLoop
from robostar_sim.dds import TOPIC_ARM_SDK, TOPIC_LOWCMD, TOPIC_LOWSTATE, DdsParticipant
from robostar_sim.g1_motors import motor_index
from robostar_sim.model import SimModel
from robostar_sim.unitree_hg import LowCmd_, LowState_, lowcmd_crc
from tests.sim.robot_mjcf import robot_mjcf

FAKE = Path(__file__).resolve().parents[2] / "scripts" / "fake_g1.py"


@pytest.fixture()
def fake_robot(tmp_path: Path, dds_domain: int) -> Iterator[int]:
    """A fake G1 process on a private DDS domain (loopback); yields the domain id."""
    domain = dds_domain
    xml = tmp_path / "robot.xml"
    xml.write_text(robot_mjcf())
    proc = subprocess.Popen(
        [sys.executable, str(FAKE), "--domain", str(domain), "--interface", "lo",
         "--model", str(xml), "--mode-machine", "5", "--state-every", "2", "--duration", "30"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        yield domain
    finally:
        proc.terminate()
        out, _ = proc.communicate(timeout=10)
        print(out)


@pytest.fixture()
def participant(fake_robot: int) -> Iterator[DdsParticipant]:
    """This process' participant on the fake robot's domain, closed after the test."""
    with DdsParticipant(fake_robot, network_interface="lo") as p:
        yield p


def wait_for(predicate, timeout: float = 15.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def latest_state(reader, timeout: float = 15.0) -> LowState_:
    box: list[LowState_] = []

    def got() -> bool:
        s = reader.take_latest()
        if s is not None:
            box.append(s)
        return bool(box)

    assert wait_for(got, timeout), "no rt/lowstate from the fake robot"
    return box[-1]


def make_bridge(sm: SimModel, **cfg) -> G1Bridge:
    # generous state timeout: these tests check the protocol, not the timing of a loaded machine
    config = BridgeConfig(
        **{"control_rate_hz": 250.0, "ramp_in_s": 0.3, "state_timeout_s": 1.0, **cfg}
    )
    return G1Bridge(sm.names, sm.lower, sm.upper, sm.torque_limit, config=config)


@pytest.mark.slow
def test_round_trip_bridge_to_fake_robot_and_back(
    participant: DdsParticipant, test_sim_model
) -> None:
    bridge = make_bridge(test_sim_model, armed=True)
    loop = BridgeLoop(bridge, participant)
    loop.start()
    try:
        assert wait_for(lambda: bridge.state is BridgeState.RUNNING), "bridge never got state"
        assert bridge.mode_machine == 5
        now = time.monotonic()
        for k in range(400):
            bridge.add_reference(now + 0.02 * k, ["left_elbow_joint"], [0.7])
        i = test_sim_model.index("left_elbow_joint")
        assert wait_for(lambda: abs(bridge.joint_state().position[i] - 0.7) < np.radians(5), 15.0)
        assert bridge.sent_commands > 100
    finally:
        loop.stop()


@pytest.mark.slow
def test_fake_robot_ignores_bad_crc_and_wrong_mode_machine(participant: DdsParticipant) -> None:
    writer = participant.writer(TOPIC_LOWCMD, LowCmd_)
    reader = participant.reader(TOPIC_LOWSTATE, LowState_)
    elbow = motor_index("left_elbow_joint")
    q0 = latest_state(reader).motor_state[elbow].q

    def command(mode_machine: int, corrupt: bool) -> LowCmd_:
        cmd = LowCmd_()
        cmd.mode_machine = mode_machine
        m = cmd.motor_cmd[elbow]
        m.mode, m.q, m.kp, m.kd = 1, 1.0, 40.0, 1.0
        cmd.crc = lowcmd_crc(cmd) ^ (0x10 if corrupt else 0)
        return cmd

    def drive(cmd: LowCmd_, seconds: float) -> float:
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            writer.write(cmd)
            time.sleep(0.004)
        return latest_state(reader).motor_state[elbow].q

    assert drive(command(5, corrupt=True), 0.8) == pytest.approx(q0, abs=0.02)  # bad CRC
    assert drive(command(3, corrupt=False), 0.8) == pytest.approx(q0, abs=0.02)  # wrong mode
    assert drive(command(5, corrupt=False), 1.5) == pytest.approx(1.0, abs=0.1)  # valid: moves


@pytest.mark.slow
def test_dry_run_sends_nothing(participant: DdsParticipant, test_sim_model) -> None:
    spy_arm = participant.reader(TOPIC_ARM_SDK, LowCmd_)
    spy_low = participant.reader(TOPIC_LOWCMD, LowCmd_)
    bridge = make_bridge(test_sim_model, armed=False)
    loop = BridgeLoop(bridge, participant)
    loop.start()
    try:
        assert wait_for(lambda: bridge.state is BridgeState.RUNNING), "bridge never got state"
        bridge.add_reference(time.monotonic(), ["left_elbow_joint"], [0.7])
        time.sleep(1.0)
        assert spy_arm.take_all() == [] and spy_low.take_all() == []
        assert bridge.sent_commands == 0
    finally:
        loop.stop()
