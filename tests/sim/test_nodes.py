"""The two ROS nodes as processes: sim node tracks references and survives malformed messages;
bridge node drives the fake G1 (armed) or nothing (dry run)."""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.node import Node  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from rclpy.time import Time  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from robostar_core import topics as T  # noqa: E402
from tests.sim.robot_mjcf import robot_mjcf  # noqa: E402

FAKE = Path(__file__).resolve().parents[2] / "scripts" / "fake_g1.py"
pytestmark = pytest.mark.slow


class Probe:
    """A test-side node: publishes references, collects joint states and hand commands."""

    def __init__(self) -> None:
        rclpy.init()
        self.node = Node("sim_test_probe")
        self.states: list[JointState] = []
        self.hands: list[JointState] = []
        self.node.create_subscription(
            JointState, T.JOINT_STATES, self.states.append, T.qos_profile(T.JOINT_STATES)
        )
        self.node.create_subscription(
            JointState, "/hand_left/joint_commands", self.hands.append, qos_profile_sensor_data
        )
        self.pub = self.node.create_publisher(
            JointState, T.JOINT_REFERENCE, T.qos_profile(T.JOINT_REFERENCE)
        )
        # the left Wuji driver's state topic (the vendor's dual-hand launch names it by side)
        self.hand_pub = self.node.create_publisher(
            JointState, "/hand_left/joint_states", qos_profile_sensor_data
        )
        self.events: list = []
        from robostar_msgs.msg import PipelineEvent

        self.node.create_subscription(
            PipelineEvent, T.EVENTS, self.events.append, T.qos_profile(T.EVENTS)
        )

    def send_hand_state(self, q: float) -> None:
        msg = JointState()
        msg.name = [f"finger{f}_joint{j}" for f in range(1, 6) for j in range(1, 5)]
        msg.position = [float(q)] * 20
        self.hand_pub.publish(msg)

    def send_elbow_and_finger_reference(self) -> None:
        """3 s of references: left elbow 0.5 rad, a left finger joint 0.7 rad."""
        now = self.now()
        for k in range(150):
            self.send(["left_elbow_joint", "left_finger2_joint1"], [0.5, 0.7], stamp=now + 0.02 * k)

    def spin(self, seconds: float, until=None) -> bool:
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            rclpy.spin_once(self.node, timeout_sec=0.05)
            if until is not None and until():
                return True
        return until is None

    def send(self, names, positions, stamp: float | None = None) -> None:
        msg = JointState()
        msg.name = list(names)
        msg.position = [float(v) for v in positions]
        if stamp is not None:
            msg.header.stamp = Time(nanoseconds=int(stamp * 1e9)).to_msg()
        self.pub.publish(msg)

    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def position(self, name: str) -> float:
        last = self.states[-1]
        return last.position[list(last.name).index(name)]

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.shutdown()


def start(args: list[str], env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True,
    )  # fmt: skip


def stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    try:
        out, _ = proc.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out


@pytest.fixture()
def robot_xml(tmp_path: Path) -> Path:
    path = tmp_path / "robot.xml"
    path.write_text(robot_mjcf())
    return path


def test_sim_node_tracks_references_and_drops_malformed_ones(ros_env, robot_xml) -> None:
    node = start(
        ["-m", "robostar_sim.node", "--ros-args", "-p", f"model_path:={robot_xml}"], ros_env
    )
    probe = Probe()
    try:
        assert probe.spin(30.0, until=lambda: bool(probe.states)), "no /joint_states"
        assert len(probe.states[-1].name) == 57
        probe.send(["nose_joint"], [0.0])  # unknown name
        probe.send(["left_elbow_joint"], [float("nan")])  # NaN
        probe.send(["left_elbow_joint"], [0.1, 0.2])  # length mismatch
        now = probe.now()
        for k in range(300):  # 6 s of references: slack for a loaded test machine
            probe.send(["left_elbow_joint"], [0.4], stamp=now + 0.02 * k)
        n_before = len(probe.states)
        assert probe.spin(20.0, until=lambda: abs(probe.position("left_elbow_joint") - 0.4) < 0.02)
        # the first malformed ones may have gone out before the node's side of the discovery
        # matched the probe (a VOLATILE reader then never sees them): send them again now
        # that tracking shows the connection is up
        probe.send(["nose_joint"], [0.0])
        probe.send(["left_elbow_joint"], [float("nan")])
        probe.send(["left_elbow_joint"], [0.1, 0.2])
        probe.spin(0.5)
        assert len(probe.states) > n_before  # still publishing
        assert node.poll() is None  # still alive
    finally:
        probe.close()
        out = stop(node)
    assert "dropped joint reference" in out


@pytest.mark.parametrize("armed", [True, False])
def test_bridge_node_drives_the_fake_robot_only_when_armed(ros_env, robot_xml, armed) -> None:
    domain = ros_env["ROS_DOMAIN_ID"]
    fake = start([str(FAKE), "--domain", domain, "--model", str(robot_xml), "--state-every", "2"],
                 ros_env)  # fmt: skip
    bridge = start(
        ["-m", "robostar_sim.bridge_node", "--ros-args", "-p", f"model_path:={robot_xml}",
         "-p", "network_interface:=lo", "-p", f"dds_domain:={domain}",
         "-p", f"armed:={'true' if armed else 'false'}", "-p", "ramp_in_s:=0.3",
         "-p", "state_timeout_s:=1.0", "-p", "control_rate_hz:=250.0"],
        ros_env,
    )  # fmt: skip
    probe = Probe()
    try:
        assert probe.spin(40.0, until=lambda: bool(probe.states)), "bridge published no state"
        probe.send_elbow_and_finger_reference()
        moved = probe.spin(8.0, until=lambda: abs(probe.position("left_elbow_joint") - 0.5) < 0.1)
        assert moved is armed
        assert probe.hands == []  # no hand state yet: no hand command, whatever the references
        for _ in range(20):
            probe.send_hand_state(0.25)
            probe.spin(0.05)
        if armed:
            assert probe.spin(3.0, until=lambda: len(probe.hands) > 5)
            first = probe.hands[0]
            assert first.name[0] == "finger1_joint1" and len(first.name) == 20
            assert first.position[0] == pytest.approx(0.25)  # starts at the measured pose
        else:
            probe.spin(1.0)
            assert probe.hands == []
    finally:
        probe.close()
        out_bridge = stop(bridge)
        out_fake = stop(fake)
    assert ("ARMED" if armed else "DRY RUN") in out_bridge
    accepted = int(re.search(r"accepted (\d+)", out_fake).group(1))
    assert (accepted > 100) if armed else (accepted == 0)


def test_bridge_node_without_hands_follows_the_arm_joints_of_full_references(
    ros_env, robot_xml
) -> None:
    """The retarget node's references name hand joints too; with hands:=false (or a waist-locked
    G1) the bridge takes the joints it drives instead of dropping every message."""
    domain = ros_env["ROS_DOMAIN_ID"]
    fake = start([str(FAKE), "--domain", domain, "--model", str(robot_xml), "--state-every", "2"],
                 ros_env)  # fmt: skip
    bridge = _bridge(domain, robot_xml, ros_env, "-p", "hands:=false")
    probe = Probe()
    try:
        assert probe.spin(40.0, until=lambda: bool(probe.states)), "bridge published no state"
        probe.send_elbow_and_finger_reference()
        assert probe.spin(8.0, until=lambda: abs(probe.position("left_elbow_joint") - 0.5) < 0.1)
    finally:
        probe.close()
        out_bridge = stop(bridge)
        stop(fake)
    assert "dropped joint reference" not in out_bridge and probe.hands == []


def test_bridge_node_rejects_a_bad_mode(ros_env) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "robostar_sim.bridge_node", "--ros-args", "-p", "mode:=walk"],
        env=ros_env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode != 0
    assert "mode='walk' must be one of" in out.stdout + out.stderr


def test_bridge_node_survives_its_own_emergency_stop(ros_env, robot_xml) -> None:
    """INFO (armed, tracking) then ERROR (ESTOP) through one live bridge: it logs both and keeps
    running (rclpy forbids two severities at one logging call site; this once killed the
    bridge exactly when it entered its emergency stop)."""
    domain = ros_env["ROS_DOMAIN_ID"]
    fake = start([str(FAKE), "--domain", domain, "--model", str(robot_xml), "--state-every", "2"],
                 ros_env)  # fmt: skip
    bridge = start(
        ["-m", "robostar_sim.bridge_node", "--ros-args", "-p", f"model_path:={robot_xml}",
         "-p", "network_interface:=lo", "-p", f"dds_domain:={domain}", "-p", "armed:=true",
         "-p", "ramp_in_s:=0.3", "-p", "state_timeout_s:=0.5", "-p", "control_rate_hz:=250.0"],
        ros_env,
    )  # fmt: skip
    probe = Probe()
    try:
        assert probe.spin(40.0, until=lambda: bool(probe.states)), "bridge published no state"
        now = probe.now()
        for k in range(50):
            probe.send(["left_elbow_joint"], [0.3], stamp=now + 0.02 * k)
        probe.spin(2.0)
        stop(fake)  # the robot's state stream stops: stale state -> latched ESTOP
        probe.spin(3.0)
        assert bridge.poll() is None, "the bridge died on its emergency stop"
    finally:
        probe.close()
        out_bridge = stop(bridge)
        if fake.poll() is None:
            stop(fake)
    assert re.search(r"\[ERROR\].*bridge estop", out_bridge), out_bridge[-3000:]
    assert "[INFO]" in out_bridge and "Logger severity" not in out_bridge


def _bridge(domain: str, robot_xml, env, *extra: str) -> subprocess.Popen:
    return start(
        ["-m", "robostar_sim.bridge_node", "--ros-args", "-p", f"model_path:={robot_xml}",
         "-p", "network_interface:=lo", "-p", f"dds_domain:={domain}", "-p", "armed:=true",
         "-p", "ramp_in_s:=0.3", "-p", "state_timeout_s:=1.0", "-p", "control_rate_hz:=250.0",
         *extra],
        env,
    )  # fmt: skip


@pytest.mark.parametrize("stuck", [False, True])
def test_lowcmd_releases_unitree_motion_control_or_refuses_to_arm(
    ros_env, robot_xml, stuck
) -> None:
    """Unitree's low-level examples release the motion switcher's mode before rt/lowcmd: the
    bridge does the same, and stays in dry run when the mode will not go."""
    domain = ros_env["ROS_DOMAIN_ID"]
    stuck_flag = ["--stuck-mode"] if stuck else []
    fake = start([str(FAKE), "--domain", domain, "--model", str(robot_xml), "--state-every", "2",
                  "--motion-mode", "ai", *stuck_flag], ros_env)  # fmt: skip
    bridge = _bridge(domain, robot_xml, ros_env, "-p", "mode:=lowcmd", "-p", "hands:=false")
    probe = Probe()
    try:
        assert probe.spin(60.0, until=lambda: bool(probe.states)), "bridge published no state"
        probe.spin(2.0)
    finally:
        probe.close()
        out_bridge = stop(bridge)
        out_fake = stop(fake)
    accepted = int(re.search(r"accepted (\d+)", out_fake).group(1))
    if stuck:
        assert "not arming" in out_bridge and "'ai' is still active" in out_bridge
        assert "DRY RUN" in out_bridge and accepted == 0
    else:
        assert "ARMED: lowcmd" in out_bridge and "motion mode at exit ''" in out_fake
        assert accepted > 100
        assert re.search(r"rejected while a motion mode ran 0\b", out_fake)


def test_a_motor_fault_damps_to_a_stop_and_is_reported(ros_env, robot_xml) -> None:
    domain = ros_env["ROS_DOMAIN_ID"]
    fake = start([str(FAKE), "--domain", domain, "--model", str(robot_xml), "--state-every", "2",
                  "--fault-after", "6", "--fault-joint", "left_elbow_joint",
                  "--fault-code", "0x200"], ros_env)  # fmt: skip
    bridge = _bridge(domain, robot_xml, ros_env)
    probe = Probe()
    try:
        assert probe.spin(40.0, until=lambda: bool(probe.states))
        failed = lambda: [e for e in probe.events if e.stage == "controller" and e.state == 3]  # noqa: E731
        assert probe.spin(20.0, until=lambda: bool(failed()))
        assert (
            "left_elbow_joint" in failed()[0].detail and "winding overheating" in failed()[0].detail
        )
        assert bridge.poll() is None
    finally:
        probe.close()
        out_bridge = stop(bridge)
        stop(fake)
    assert re.search(r"\[ERROR\].*bridge estop.*left_elbow_joint reports error 0x200", out_bridge)


def test_waist_locked_commands_never_touch_waist_roll_or_pitch(ros_env, robot_xml) -> None:
    from robostar_sim.dds import TOPIC_LOWCMD, DdsParticipant
    from robostar_sim.g1_motors import motor_index
    from robostar_sim.unitree_hg import LowCmd_

    domain = ros_env["ROS_DOMAIN_ID"]
    fake = start([str(FAKE), "--domain", domain, "--model", str(robot_xml), "--state-every", "2"],
                 ros_env)  # fmt: skip
    bridge = _bridge(domain, robot_xml, ros_env, "-p", "mode:=lowcmd", "-p", "waist_locked:=true",
                     "-p", "hands:=false")  # fmt: skip
    spy_participant = DdsParticipant(int(domain), network_interface="lo")
    spy = spy_participant.reader(TOPIC_LOWCMD, LowCmd_, depth=64)
    probe = Probe()
    seen: list = []
    try:
        assert probe.spin(40.0, until=lambda: bool(probe.states))
        t_end = time.monotonic() + 2.0
        while time.monotonic() < t_end:
            seen += spy.take_all()
            time.sleep(0.02)
    finally:
        spy_participant.close()
        probe.close()
        stop(bridge)
        stop(fake)
    locked = (motor_index("waist_roll_joint"), motor_index("waist_pitch_joint"))
    assert len(seen) > 50
    assert all(c.motor_cmd[m].mode == 0 and c.motor_cmd[m].kp == 0.0 for c in seen for m in locked)
    assert all(c.motor_cmd[motor_index("left_knee_joint")].mode == 1 for c in seen)
