"""The simulator and the hardware bridge are one robot interface: the same driver code moves
either, and both report a JointStateSample."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from robostar_sim import JointStateSample, RobotInterface
from robostar_sim.fake_robot import FakeG1
from robostar_sim.model import GravityModel
from robostar_sim.sim import G1Sim
from tests.sim.test_bridge import make_bridge

DT = 0.002  # both run their control loop at 500 Hz
ELBOW = "left_elbow_joint"


def follow(
    robot: RobotInterface,
    seconds: float,
    *,
    before: Callable[[float], None] = lambda t: None,
    after: Callable[[float, object], None] = lambda t, out: None,
) -> JointStateSample:
    """Drive ``robot`` through the protocol only: references for the elbow at 0.6 rad, one
    control step per period (``before`` / ``after``: the plant around it, if outside)."""
    t = 0.0
    for k in range(round(seconds / DT)):
        if k % 10 == 0:  # 50 Hz references, as the retarget node sends them
            robot.add_reference(t + 0.1, [ELBOW], [0.6])
        before(t)
        after(t, robot.step(t))
        t += DT
    return robot.joint_state()


def test_the_simulator_follows_through_the_interface(test_sim_model) -> None:
    sim = G1Sim(test_sim_model)
    assert isinstance(sim, RobotInterface)
    js = follow(sim, 1.5)
    assert isinstance(js, JointStateSample) and js.names == sim.names
    assert js.position[js.names.index(ELBOW)] == pytest.approx(0.6, abs=np.radians(4))
    assert js.stamp == pytest.approx(1.5, abs=DT)


def test_the_bridge_follows_through_the_same_interface(test_sim_model) -> None:
    body = [n for n in test_sim_model.names if "finger" not in n]
    gravity = GravityModel(test_sim_model, body).torque
    bridge = make_bridge(test_sim_model, [], gravity=gravity)
    assert isinstance(bridge, RobotInterface)
    fake = FakeG1(test_sim_model)
    state_times: list[float] = []

    def measure(t: float) -> None:  # the robot: physics, then its LowState_
        fake.step(t)
        bridge.on_lowstate(fake.lowstate(), t)
        state_times.append(t)

    def actuate(t: float, out) -> None:
        if out.sent and out.lowcmd is not None:
            fake.on_lowcmd(out.lowcmd, t)

    js = follow(bridge, 1.5, before=measure, after=actuate)
    assert isinstance(js, JointStateSample)
    assert not any("finger" in n for n in js.names)  # no hand state arrived: not reported
    assert js.position[js.names.index(ELBOW)] == pytest.approx(0.6, abs=np.radians(4))
    assert fake.joint_position(ELBOW) == pytest.approx(0.6, abs=np.radians(4))
    assert js.stamp == state_times[-1]  # stamped when the robot's latest state arrived
