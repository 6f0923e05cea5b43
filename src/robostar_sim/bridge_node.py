"""robostar_sim bridge node: joint references in, a real G1 + Wuji hands moving, /joint_states out.

Thin ROS shell over :class:`robostar_sim.bridge.G1Bridge` and
:class:`robostar_sim.bridge_loop.BridgeLoop`.
The body talks Unitree's low-level DDS directly (`rt/lowstate`, `rt/arm_sdk` or `rt/lowcmd` on the
robot's DDS domain / network interface); the hands talk to the Wuji driver's ROS topics.

    .venv/bin/python -m robostar_sim.bridge_node --ros-args -p network_interface:=eth0 \\
        -p armed:=true

It is a DRY RUN unless `armed` is true: commands are computed (and counted) but nothing is
written, neither to the robot nor to the hand drivers.

Topics:
    subscribes /robostar/joint_reference (sensor_msgs/JointState; RELIABLE, KEEP_LAST 100).
    publishes /joint_states (sensor_msgs/JointState; RELIABLE, KEEP_LAST 10): measured body joints
        (from `rt/lowstate`) and hand joints (from the hand drivers) at `publish_rate_hz`.
    publishes /{left_hand_ns,right_hand_ns}/joint_commands (sensor_msgs/JointState, sensor-data
        QoS = BEST_EFFORT, as the Wuji driver subscribes): all 20 names `finger{f}_joint{j}`
        [rad], only once that hand's state has arrived.
    subscribes /{left_hand_ns,right_hand_ns}/joint_states (sensor-data QoS).
    publishes /robostar/events (robostar_msgs/PipelineEvent): a FAILED event of stage
        "controller" with the reason when the bridge enters its emergency stop.

Parameters (read at start-up):
    armed (bool, false): write commands (else dry run).
    mode (str, "arm_sdk"): "arm_sdk" (upper-body overlay; the robot keeps balance) or "lowcmd"
        (every motor; robot on a gantry).
    network_interface (str, ""): interface of the robot network ("" = Cyclone's choice).
    dds_domain (int, 0): DDS domain of the robot (Unitree uses 0); independent of ROS_DOMAIN_ID.
    dds_peers (str, ""): comma-separated unicast discovery peers (a network without multicast;
        a loopback interface adds 127.0.0.1 by itself, see robostar_sim.dds).
    model_path (str, ""): robot MJCF for joint/torque limits and gravity ("" = project robot).
    hands (bool, true): drive the hands too.
    left_hand_ns, right_hand_ns (str, "hand_left" / "hand_right"): namespaces of the two Wuji
        drivers (the names the vendor's dual-hand launch gives them).
    waist_locked (bool, false): a waist-locked G1: waist roll / pitch are never commanded.
    motor_temperature_limit_c (float, 80): e-stop when a commanded motor is this hot.
    release_motion_control (bool, true): in lowcmd mode, release Unitree's motion control over
        the motion switcher service before arming; stay in dry run while a mode stays active.
    publish_rate_hz, control_rate_hz, kp_scale, kd_scale, reference_timeout_s, hold_s, stop_ramp_s,
    ramp_in_velocity, state_timeout_s, ramp_in_s, gravity_compensation (default true),
    verify_state_crc (default true).
"""

from __future__ import annotations

import numpy as np
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from robostar_msgs.msg import PipelineEvent
from sensor_msgs.msg import JointState

from robostar_core import topics as T
from robostar_core.events import EventState
from robostar_core.interfaces import (
    InvalidMessageError,
    event_msg,
    joint_sample_from_msg,
    joint_state_msg,
)
from robostar_core.params import Param, declare_parameters
from robostar_core.rosmain import run_node
from robostar_sim.bridge import MODES, BridgeConfig, BridgeState, G1Bridge
from robostar_sim.bridge_loop import BridgeLoop
from robostar_sim.controller import TRACKING_PARAMETERS, follower_config
from robostar_sim.dds import DdsParticipant, dds_version
from robostar_sim.exceptions import BridgeError, RobostarSimError
from robostar_sim.g1_motors import ARM_SDK_JOINTS, G1_MOTOR_NAMES
from robostar_sim.model import GravityModel, build_sim_model, default_model_path
from robostar_sim.motion_switcher import MotionSwitcherClient, release_motion_control
from robostar_sim.vendor import WAIST_LOCKED_INVALID, WUJI_HAND_NAMESPACES

__all__ = ["BridgeNode", "main"]

PARAMETERS: dict[str, Param] = {
    # the Wuji driver's dual-hand launch names its topics by handedness (robostar_sim.vendor)
    "armed": Param(False, "write commands to the robot and hands (false = dry run)"),
    "mode": Param(
        "arm_sdk", "arm_sdk (upper-body overlay) or lowcmd (all motors, gantry)", choices=MODES
    ),
    "network_interface": Param("", "robot network interface, e.g. eth0 (empty = any)"),
    "dds_domain": Param(0, "DDS domain of the robot's low-level topics"),
    "dds_peers": Param(
        "",
        "comma-separated unicast discovery peers (host or host:port) for a network without "
        "multicast; a loopback network_interface adds 127.0.0.1 by itself",
    ),
    "model_path": Param("", "robot MJCF for limits and gravity; empty = the project robot"),
    "hands": Param(True, "drive the Wuji hands through their driver topics"),
    "left_hand_ns": Param(WUJI_HAND_NAMESPACES["left"], "namespace of the left Wuji driver"),
    "right_hand_ns": Param(WUJI_HAND_NAMESPACES["right"], "namespace of the right Wuji driver"),
    "waist_locked": Param(
        False, "a G1 with locked waist roll/pitch: leave them out of every command"
    ),
    "motor_temperature_limit_c": Param(80.0, "e-stop when a commanded motor is this hot [degC]"),
    "release_motion_control": Param(
        True,
        "lowcmd: release Unitree's motion control (motion switcher) before arming; "
        "refuse to arm while a mode stays active",
    ),
    "publish_rate_hz": Param(100.0, "/joint_states publish rate [Hz]", positive=True),
    "control_rate_hz": Param(
        500.0, "command rate to the robot [Hz] (Unitree examples: 500)", positive=True
    ),
    "state_timeout_s": Param(0.1, "e-stop when rt/lowstate is silent this long [s]", positive=True),
    "ramp_in_s": Param(2.0, "blend-weight / gain ramp at start and on e-stop [s]", positive=True),
    "gravity_compensation": Param(
        True, "send model gravity torques as feed-forward tau (the vendor's gains sag without it)"
    ),
    "verify_state_crc": Param(True, "drop rt/lowstate samples with a wrong CRC"),
    **TRACKING_PARAMETERS,
}


class BridgeNode(Node):
    """Drives the G1 + hands from the joint-reference stream; publishes measured joint states."""

    def __init__(self) -> None:
        super().__init__("robostar_bridge")
        p = declare_parameters(self, PARAMETERS)
        sm = build_sim_model(p["model_path"] or default_model_path())
        allowed = set(ARM_SDK_JOINTS if p["mode"] == "arm_sdk" else G1_MOTOR_NAMES)
        if p["waist_locked"]:
            allowed -= set(WAIST_LOCKED_INVALID)
        names = [
            n for n in sm.names if n in allowed or (p["hands"] and "finger" in n)
        ]  # joints of the model the bridge may drive
        idx = [sm.index(n) for n in names]
        body = [n for n in names if n in allowed]
        peers = [a.strip() for a in str(p["dds_peers"]).split(",") if a.strip()]
        participant = DdsParticipant(
            int(p["dds_domain"]), network_interface=p["network_interface"] or None, peers=peers
        )
        armed = bool(p["armed"])
        if armed and p["mode"] == "lowcmd" and p["release_motion_control"]:
            try:  # as Unitree's low-level examples do before writing rt/lowcmd
                release_motion_control(MotionSwitcherClient(participant, timeout_s=2.0))
            except BridgeError as e:
                self.get_logger().error(f"not arming: {e}")
                armed = False
        config = BridgeConfig(
            mode=p["mode"],
            armed=armed,
            waist_locked=bool(p["waist_locked"]),
            motor_temperature_limit_c=float(p["motor_temperature_limit_c"]),
            state_timeout_s=p["state_timeout_s"],
            ramp_in_s=p["ramp_in_s"],
            control_rate_hz=p["control_rate_hz"],
            verify_state_crc=bool(p["verify_state_crc"]),
            kp_scale=p["kp_scale"],
            kd_scale=p["kd_scale"],
            follower=follower_config(p),
        )
        gravity = GravityModel(sm, body).torque if p["gravity_compensation"] else None
        self.bridge = G1Bridge(
            names,
            sm.lower[idx],
            sm.upper[idx],
            sm.torque_limit[idx],
            config=config,
            gravity=gravity,
        )
        # a reference may name any joint of the robot model; the bridge takes the ones it drives
        # (with hands off, or on a waist-locked G1, the rest are left out, not the whole message)
        self._known = set(sm.names)
        self._driven = set(names)
        self._hand_pubs = {}
        if p["hands"]:
            for side in ("left", "right"):
                ns = p[f"{side}_hand_ns"].strip("/")
                self._hand_pubs[side] = self.create_publisher(
                    JointState, f"/{ns}/joint_commands", qos_profile_sensor_data
                )
                self.create_subscription(
                    JointState,
                    f"/{ns}/joint_states",
                    lambda msg, side=side: self._on_hand_state(side, msg),
                    qos_profile_sensor_data,
                )
        self._pub = self.create_publisher(JointState, T.JOINT_STATES, T.qos_profile(T.JOINT_STATES))
        self.create_subscription(
            JointState, T.JOINT_REFERENCE, self._on_reference, T.qos_profile(T.JOINT_REFERENCE)
        )
        self._pub_events = self.create_publisher(PipelineEvent, T.EVENTS, T.qos_profile(T.EVENTS))
        self.create_timer(1.0 / p["publish_rate_hz"], self._publish)
        self.loop = BridgeLoop(self.bridge, participant, hand_sink=self._send_hand, clock=self._now)
        self._last_state = self.bridge.state
        self._refusal_reported = False
        self.loop.start()
        self.get_logger().info(
            f"{'ARMED' if config.armed else 'DRY RUN'}: {config.mode} on DDS domain "
            f"{p['dds_domain']} ({p['network_interface'] or 'any interface'}), "
            f"{len(body)} body joints, {len(names) - len(body)} hand joints; {dds_version()}"
        )

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_reference(self, msg: JointState) -> None:
        try:
            sample = joint_sample_from_msg(msg, known=self._known)
            keep = [i for i, n in enumerate(sample.names) if n in self._driven]
            if not keep:
                return
            self.bridge.add_reference(
                sample.stamp,
                [sample.names[i] for i in keep],
                sample.positions[keep],
                None if sample.velocities is None else sample.velocities[keep],
            )
        except (InvalidMessageError, RobostarSimError) as e:
            self.get_logger().warn(f"dropped joint reference: {e}", throttle_duration_sec=1.0)

    def _on_hand_state(self, side: str, msg: JointState) -> None:
        if len(msg.name) != len(msg.position):
            self.get_logger().warn(f"dropped {side} hand state: names/positions lengths differ")
            return
        self.bridge.on_hand_state(side, list(msg.name), np.asarray(msg.position, dtype=float))

    def _send_hand(self, side: str, names: list[str], positions: np.ndarray) -> None:
        """Called from the bridge thread; the ROS context may be shutting down meanwhile."""
        pub = self._hand_pubs.get(side)
        if pub is None or not self.context.ok():
            return
        try:
            pub.publish(joint_state_msg(names, positions, stamp=self.get_clock().now().to_msg()))
        except RuntimeError:  # rclpy's RCLError once the context is gone (shutdown race)
            if self.context.ok():
                raise

    def _report_refusal(self) -> None:
        """Once: a peer with other type information was refused (BridgeLoop.refused)."""
        if self.loop.refused is None or self._refusal_reported:
            return
        self._refusal_reported = True
        self.get_logger().error(str(self.loop.refused))
        now = self.get_clock().now().to_msg()
        ev = event_msg("controller", EventState.FAILED, detail=str(self.loop.refused), stamp=now)
        self._pub_events.publish(ev)

    def _publish(self) -> None:
        self._report_refusal()
        state = self.bridge.state
        if state is not self._last_state:
            reason = f" ({self.bridge.estop_reason})" if state is BridgeState.ESTOP else ""
            if self.loop.error is not None:
                reason += f"; loop error: {self.loop.error!r}"
            if state is BridgeState.ESTOP:  # one call site per severity (rclpy requires it)
                self.get_logger().error(f"bridge {state.value}{reason}")
                now = self.get_clock().now().to_msg()
                detail = f"emergency stop{reason}"
                ev = event_msg("controller", EventState.FAILED, detail=detail, stamp=now)
                self._pub_events.publish(ev)
            else:
                self.get_logger().info(f"bridge {state.value}{reason}")
            self._last_state = state
        if not self.bridge.has_state:  # nothing measured yet: publish nothing rather than zeros
            rejected = self.bridge.rejected_states
            if rejected:
                self.get_logger().warn(
                    f"{rejected} rt/lowstate samples dropped for a wrong CRC and none accepted "
                    "(see the verify_state_crc parameter)",
                    throttle_duration_sec=5.0,
                )
            return
        js = self.bridge.joint_state()
        self._pub.publish(
            joint_state_msg(
                js.names, js.position, js.velocity, js.effort, stamp=self.get_clock().now().to_msg()
            )
        )

    def destroy_node(self) -> None:
        self.loop.stop()
        self.loop.participant.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(BridgeNode, args)


if __name__ == "__main__":
    main()
