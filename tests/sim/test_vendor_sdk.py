"""The bridge against Unitree's own Python SDK playing the robot, in a separate process.

`tests/sim/vendor_robot.py` is written with `unitree_sdk2py` only (types, channels, CRC, RPC
server); the bridge runs here on the project's Cyclone DDS, as it would against a real G1. The
project's own fake robot (`robostar_sim.fake_robot`) stays for the fault cases the SDK cannot
produce (motor errors, bad CRCs, stuck motion modes).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from robostar_sim.bridge import BridgeConfig, BridgeState, G1Bridge
from robostar_sim.bridge_loop import BridgeLoop
from robostar_sim.dds import DdsParticipant, dds_version
from robostar_sim.g1_motors import motor_index
from robostar_sim.motion_switcher import MotionSwitcherClient, release_motion_control

VENDOR_ROBOT = Path(__file__).with_name("vendor_robot.py")
RATE_HZ = 500.0  # Unitree's examples' control rate


def wait_for(predicate, timeout: float) -> bool:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def test_the_sdk_runs_the_cyclone_dds_version_it_pins() -> None:
    from importlib.metadata import requires

    pins = [r for r in requires("unitree_sdk2") or [] if r.startswith("cyclonedds")]
    assert pins == ["cyclonedds==0.10.2"]
    assert dds_version().startswith("Cyclone DDS 0.10.2 ")


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["arm_sdk", "lowcmd"])
def test_bridge_drives_a_robot_played_by_unitrees_sdk(
    mode: str, tmp_path: Path, test_sim_model, dds_domain: int
) -> None:
    report_path, stop_file = tmp_path / "report.json", tmp_path / "stop"
    # the robot runs until the test has seen the damping commands (a fixed lifetime ran out on
    # a loaded machine before the e-stop, and the damping phase was never recorded)
    robot = subprocess.Popen(
        [sys.executable, str(VENDOR_ROBOT), "--domain", str(dds_domain), "--interface", "lo",
         "--motion-mode", "ai", "--duration", "90", "--stop-file", str(stop_file),
         "--report", str(report_path)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    sm = test_sim_model
    names = [n for n in sm.names if motor_index(n) is not None and "hip" not in n]
    idx = [sm.index(n) for n in names]
    config = BridgeConfig(
        mode=mode, armed=True, control_rate_hz=RATE_HZ, ramp_in_s=0.5, state_timeout_s=1.0
    )
    bridge = G1Bridge(names, sm.lower[idx], sm.upper[idx], sm.torque_limit[idx], config=config)
    try:
        with DdsParticipant(dds_domain, network_interface="lo") as participant:
            if mode == "lowcmd":  # as Unitree's low-level examples do before writing rt/lowcmd
                client = MotionSwitcherClient(participant, timeout_s=1.0)
                assert release_motion_control(client, attempts=15, wait_s=0.5) == ""
            loop = BridgeLoop(bridge, participant)
            loop.start()
            try:
                assert wait_for(lambda: bridge.state is BridgeState.RUNNING, 20.0), "no state"
                now = time.monotonic()
                for k in range(100):
                    bridge.add_reference(now + 0.02 * k, ["left_elbow_joint"], [0.5])
                time.sleep(2.5)
                t_stop = time.monotonic()
                bridge.estop("end of test")
                time.sleep(0.6)
            finally:
                loop.stop()
                stop_file.touch()
            assert loop.error is None and loop.refused is None
            assert loop.type_guard is not None and loop.type_guard.matched >= 1  # SDK types agree
    finally:
        out, _ = robot.communicate(timeout=60)
        print(out)
    report = json.loads(report_path.read_text())
    topic = "rt/arm_sdk" if mode == "arm_sdk" else "rt/lowcmd"
    cmds = [c for c in report["commands"] if c["topic"] == topic]
    assert len(cmds) > 500 and len(cmds) == len(report["commands"])  # nothing on the other topic

    # every command carries a CRC the SDK's own CRC accepts, and the robot's mode_machine
    assert all(c["crc_valid"] for c in cmds)
    assert {c["mode_machine"] for c in cmds} == {5}
    # commands flow without a stall (the SDK's reader keeps the newest of a burst); the rate
    # itself is a benchmark's business: on a loaded machine the loop runs slower, never stops
    t = np.array([c["t"] for c in cmds])
    assert np.diff(t).max() < 0.2 and len(t) / (t[-1] - t[0]) > 0.25 * RATE_HZ

    elbow = motor_index("left_elbow_joint")
    first, running = cmds[0], [c for c in cmds if c["t"] < t_stop]
    if mode == "arm_sdk":  # the blend weight ramps 0 -> 1; gains are the vendor's at once
        assert first["weight"] < 0.1 and max(c["weight"] for c in running) == pytest.approx(1.0)
    else:  # every commanded motor's stiffness ramps in from 0
        assert first["kp"][elbow] < 0.1 * max(c["kp"][elbow] for c in running)
        assert [c[0] for c in report["motion_switcher_calls"]][:2] == [1001, 1003]
    assert max(c["q"][elbow] for c in running) == pytest.approx(0.5, abs=0.05)
    # damping on stop: no stiffness, damping on every commanded motor, latched. The robot stamps
    # a command when its reader runs, so on a loaded machine commands written just before the
    # e-stop may arrive a little after it: the first damping command is looked for within 0.5 s
    # of the e-stop, and from it on nothing else may arrive.
    commanded = [motor_index(n) for n in names]

    def damping(c: dict) -> bool:
        return all(c["kp"][m] == 0.0 and c["kd"][m] > 0.0 for m in commanded)

    first_damping = next(i for i, c in enumerate(cmds) if c["t"] >= t_stop and damping(c))
    assert cmds[first_damping]["t"] < t_stop + 0.5
    stopped = cmds[first_damping:]
    assert len(stopped) > 50
    tracking = [c for c in running if cmds[0]["t"] + 1.0 < c["t"] < t_stop - 0.1]
    assert tracking and not any(damping(c) for c in tracking)
    for c in stopped:
        assert all(c["kp"][m] == 0.0 and c["kd"][m] > 0.0 for m in commanded)
        assert all(c["mode"][m] == 1 for m in commanded)


def test_project_idl_types_are_the_sdks_by_xtypes_type_identifier() -> None:
    """Same type names and complete XTypes type identifiers as the SDK's generated IDL."""
    import types as pytypes

    sys.modules.setdefault("unitree_sdk2py.b2", pytypes.ModuleType("unitree_sdk2py.b2"))
    from unitree_sdk2py.idl.unitree_api.msg import dds_ as api
    from unitree_sdk2py.idl.unitree_hg.msg import dds_ as hg

    from robostar_sim import motion_switcher, unitree_hg

    pairs = [
        (unitree_hg.LowCmd_, hg.LowCmd_),
        (unitree_hg.LowState_, hg.LowState_),
        (motion_switcher.Request_, api.Request_),
        (motion_switcher.Response_, api.Response_),
    ]
    for ours, theirs in pairs:
        assert ours.__idl_typename__ == theirs.__idl_typename__
        assert ours.__idl__.get_type_id() == theirs.__idl__.get_type_id(), ours.__name__


# A peer whose rt/lowstate type has the vendor's name but another layout (what a different IDL or
# DDS version looks like to discovery).
_OTHER_LOWSTATE = """
import sys, time
from dataclasses import dataclass
import cyclonedds.idl as idl, cyclonedds.idl.annotations as annotate, cyclonedds.idl.types as types
from robostar_sim.dds import DdsParticipant, TOPIC_LOWSTATE

@dataclass
@annotate.final
class LowState_(idl.IdlStruct, typename="unitree_hg.msg.dds_.LowState_"):
    mode_machine: types.uint8 = 5
    tick: types.uint32 = 0

with DdsParticipant(int(sys.argv[1]), network_interface="lo") as p:
    w = p.writer(TOPIC_LOWSTATE, LowState_)
    t0 = time.monotonic()
    while time.monotonic() - t0 < float(sys.argv[2]):
        w.write(LowState_()); time.sleep(0.005)
"""


@pytest.mark.slow
def test_a_peer_with_other_type_information_is_refused_and_sent_nothing(
    test_sim_model, dds_domain: int
) -> None:
    peer = subprocess.Popen([sys.executable, "-c", _OTHER_LOWSTATE, str(dds_domain), "8"])
    sm = test_sim_model
    names = ["left_elbow_joint"]
    i = [sm.index(n) for n in names]
    config = BridgeConfig(armed=True, control_rate_hz=RATE_HZ, state_timeout_s=1.0)
    bridge = G1Bridge(names, sm.lower[i], sm.upper[i], sm.torque_limit[i], config=config)
    try:
        with DdsParticipant(dds_domain, network_interface="lo") as participant:
            loop = BridgeLoop(bridge, participant)
            loop.start()
            try:
                assert wait_for(lambda: loop.refused is not None, 15.0), "mismatch not found"
                time.sleep(0.5)
            finally:
                loop.stop()
    finally:
        peer.terminate()
        peer.wait(timeout=10)
    assert "rt/lowstate" in str(loop.refused) and "0.10.2" in str(loop.refused)
    assert bridge.state is BridgeState.WAITING_FOR_STATE and bridge.sent_commands == 0
