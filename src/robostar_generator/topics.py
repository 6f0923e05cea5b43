"""Topic names and their QoS, chosen once for the whole graph.

Every node, the launcher, the recorder and the tests import these, so a topic's name, type
and QoS are defined in exactly one place (the README table is generated from the same
facts). rclpy is imported lazily: importing this module costs nothing.

Choice of QoS, per topic:

- Commands and results (text, tokens, motion clips, events, audio) are RELIABLE: losing a
  sentence or a chunk of tokens silently is worse than a little latency. VOLATILE: a node
  that starts late must not replay old sentences onto the robot.
- The joint reference stream is RELIABLE with a deep queue (100 = about 4 s at 24 fps), so a
  slow subscriber sees every frame of a trajectory rather than a jumpy subset.
- /joint_states is RELIABLE, KEEP_LAST 10, like ros2_control's joint_state_broadcaster, so
  robot_state_publisher and rosbag-style recorders with default QoS receive it.
  (A RELIABLE subscriber never receives from a BEST_EFFORT publisher; see README.)
- The Wuji hand driver's own topics are BEST_EFFORT (sensor-data QoS), as the vendor's
  driver publishes and subscribes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["TOPICS", "Topic", "qos_profile"]


@dataclass(frozen=True)
class Topic:
    """One topic of the graph: its name, message type, and QoS (reliability, depth)."""

    name: str
    msgtype: str  # ROS 2 type name, e.g. "std_msgs/msg/String"
    reliable: bool
    depth: int
    publisher: str
    description: str


TOPICS: dict[str, Topic] = {
    t.name: t
    for t in (
        Topic(
            "/robostar/audio",
            "robostar_msgs/msg/AudioChunk",
            True,
            50,
            "microphone / replay",
            "PCM audio for the ASR node",
        ),
        Topic(
            "/robostar/text",
            "std_msgs/msg/String",
            True,
            10,
            "robostar_asr, say.py",
            "one sentence per message",
        ),
        Topic(
            "/robostar/sign_tokens",
            "robostar_msgs/msg/SignTokens",
            True,
            10,
            "robostar_generator",
            "multi-scale part-wise FSQ tokens (streamed chunks)",
        ),
        Topic(
            "/robostar/motion",
            "robostar_msgs/msg/MotionClip",
            True,
            5,
            "user / replay",
            "a 133-D motion clip to play on the robot without the generator",
        ),
        Topic(
            "/robostar/motion_decoded",
            "robostar_msgs/msg/MotionClip",
            True,
            5,
            "robostar_retarget",
            "the 133-D motion decoded from tokens (what the robot follows)",
        ),
        Topic(
            "/robostar/joint_reference",
            "sensor_msgs/msg/JointState",
            True,
            100,
            "robostar_retarget",
            "robot joint references at the motion fps [rad, rad/s]",
        ),
        Topic(
            "/joint_states",
            "sensor_msgs/msg/JointState",
            True,
            10,
            "robostar_sim / hardware bridge",
            "measured joint states [rad, rad/s, N m]",
        ),
        Topic(
            "/robostar/events",
            "robostar_msgs/msg/PipelineEvent",
            True,
            50,
            "every stage",
            "progress of each utterance through the graph",
        ),
    )
}

TEXT = "/robostar/text"
AUDIO = "/robostar/audio"
SIGN_TOKENS = "/robostar/sign_tokens"
MOTION = "/robostar/motion"
MOTION_DECODED = "/robostar/motion_decoded"
JOINT_REFERENCE = "/robostar/joint_reference"
JOINT_STATES = "/joint_states"
EVENTS = "/robostar/events"


def qos_profile(topic: str) -> Any:
    """The rclpy QoSProfile for ``topic`` (one of :data:`TOPICS`)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    t = TOPICS[topic]
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=t.depth,
        reliability=ReliabilityPolicy.RELIABLE if t.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )
