"""robostar_sim node: /robostar/joint_reference in, the simulated robot's /joint_states out.

Thin ROS shell over :class:`robostar_sim.sim.G1Sim`: the simulator runs its 500 Hz torque-PD loop
in real time (wall clock) in a background thread, catching up when a tick comes late; references
are followed on the ROS clock (their header stamps are the times the robot should be at each
pose).

    .venv/bin/python -m robostar_sim.node --ros-args -p publish_rate_hz:=100.0

Topics (QoS from :mod:`robostar_core.topics`):
    subscribes /robostar/joint_reference (sensor_msgs/JointState; RELIABLE, KEEP_LAST 100,
        VOLATILE): names + positions [rad] (+ velocities [rad/s]); malformed messages (unknown
        names, NaN, length mismatch, stamps going backwards) are logged and dropped.
    publishes /joint_states (sensor_msgs/JointState; RELIABLE, KEEP_LAST 10): measured positions
        [rad], velocities [rad/s] and applied torques [N·m] at `publish_rate_hz`.

Parameters (read at start-up):
    model_path (str): robot MJCF; "" = the project robot scene (robostar_retarget's G1 + hands).
    publish_rate_hz (float): /joint_states rate [Hz] (default 100).
    kp_scale, kd_scale (float): multipliers on the per-group PD gains.
    reference_timeout_s (float): stream stale after this long past the newest reference [s].
    hold_s, stop_ramp_s (float): hold time, then stiffness ramp to a damped stop [s].
    ramp_in_velocity (float): joint speed of the ramp to a sentence's first frame [rad/s].
    gravity_compensation (bool): add the bias torques as feed-forward.
"""

from __future__ import annotations

import threading

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from robostar_core import topics as T
from robostar_core.interfaces import (
    InvalidMessageError,
    joint_sample_from_msg,
    joint_state_msg,
)
from robostar_core.params import Param, declare_parameters
from robostar_core.rosmain import run_node
from robostar_sim.controller import TRACKING_PARAMETERS, follower_config
from robostar_sim.exceptions import RobostarSimError
from robostar_sim.model import default_model_path
from robostar_sim.realtime import RateLoop, SimLoop
from robostar_sim.sim import G1Sim, SimConfig

__all__ = ["SimNode", "main"]

PARAMETERS: dict[str, Param] = {
    "model_path": Param("", "robot MJCF; empty = the project robot scene"),
    "publish_rate_hz": Param(100.0, "/joint_states publish rate [Hz]", positive=True),
    "gravity_compensation": Param(True, "add gravity/Coriolis bias torques as feed-forward"),
    "finger_speed_guard": Param(
        0.9,
        "finger servos brake above this fraction of their vendor velocity; 0 = off",
        min=0.0,
        max=1.0,
    ),
    **TRACKING_PARAMETERS,
}


class SimNode(Node):
    """Runs G1Sim in real time behind the joint-reference / joint-state topics."""

    def __init__(self) -> None:
        super().__init__("robostar_sim")
        p = declare_parameters(self, PARAMETERS)
        follower = follower_config(p)
        config = SimConfig(
            kp_scale=p["kp_scale"],
            kd_scale=p["kd_scale"],
            gravity_compensation=bool(p["gravity_compensation"]),
            speed_guard=float(p["finger_speed_guard"]),
            follower=follower,
        )
        model = p["model_path"] or str(default_model_path())
        self.sim = G1Sim(model, config=config)
        self.get_logger().info(
            f"simulating {model}: {len(self.sim.names)} joints, "
            f"{self.sim.config.control_rate_hz:.0f} Hz torque PD"
        )
        self._lock = threading.Lock()
        self._dropped = 0
        self._pub = self.create_publisher(JointState, T.JOINT_STATES, T.qos_profile(T.JOINT_STATES))
        self.create_subscription(
            JointState,
            T.JOINT_REFERENCE,
            self._on_reference,
            T.qos_profile(T.JOINT_REFERENCE),
        )
        self.create_timer(1.0 / p["publish_rate_hz"], self._publish)
        self.loop = SimLoop(
            self.sim,
            RateLoop(self.sim.config.control_rate_hz),
            now=self._now,
            lock=self._lock,
        )
        self.loop.start()

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_reference(self, msg: JointState) -> None:
        try:
            sample = joint_sample_from_msg(msg, known=self.sim.names)
            with self._lock:
                self.sim.add_reference(
                    sample.stamp, sample.names, sample.positions, sample.velocities
                )
        except (InvalidMessageError, RobostarSimError) as e:
            self._dropped += 1
            self.get_logger().warn(f"dropped joint reference: {e}", throttle_duration_sec=1.0)

    def _publish(self) -> None:
        with self._lock:
            js = self.sim.joint_state()
        self._pub.publish(
            joint_state_msg(
                js.names,
                js.position,
                js.velocity,
                js.effort,
                stamp=self.get_clock().now().to_msg(),
            )
        )

    def destroy_node(self) -> None:
        self.loop.stop()
        if rclpy.ok() and self.loop.lag_s > 0.1:
            self.get_logger().warn(
                f"simulation ended {self.loop.lag_s:.2f} s behind the wall clock"
            )
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(SimNode, args)


if __name__ == "__main__":
    main()
