"""Topic names and their QoS, chosen once for the whole graph.

Every node, the launcher, the recorder and the tests import these, so a topic's name, type
and QoS are defined in exactly one place (the README table is generated from the same
facts). rclpy is imported lazily: importing this module costs nothing.

Choice of QoS, per topic:

- Commands and results (text, tokens, motion clips, events, audio) are RELIABLE: losing a
  sentence or a chunk of tokens silently is worse than a little latency.
- The user-facing inputs /robostar/text and /robostar/motion are TRANSIENT_LOCAL with a
  lifespan of 10 s. They are often published by a short-lived process (say.py, a script)
  that writes one message and exits; DDS discovery is asymmetric, so the writer can list a
  reader as matched before the reader has matched the writer, and a VOLATILE reader drops
  what was written before. Measured here under load: the first sentence of a new say.py was
  lost by the generator or the recorder in most runs. With TRANSIENT_LOCAL the reader gets
  the sample when its side matches; the lifespan bounds replay, so a node restarted later
  never performs a sentence older than 10 s.
- /robostar/text keeps 100 samples: a RELIABLE KEEP_LAST reader overwrites the oldest unread
  sample when its history is full, so a burst of sentences deeper than the history, arriving
  while the generator is busy, lost sentences silently (seen in the soak benchmark with a
  depth of 10); a full generator queue must reject a sentence with an event instead.
- /robostar/sign_tokens keeps 100 samples for the same reason: with a small model a full
  queue of sentences (8 waiting + 1) is generated in a fraction of a second, each in up to a
  dozen streamed chunks, while the retarget node's executor may be busy; a depth of 10 could
  overwrite a sentence's chunks, its final one included, before they were taken. It is
  TRANSIENT_LOCAL with a 2 s lifespan: DDS discovery between the generator's publisher and a
  retarget node that has just subscribed took up to 2 s here, and every sentence generated
  meanwhile was lost without a word (the soak benchmark lost up to all nine of a burst); the
  generator's history now reaches the subscription once matched. The lifespan is shorter than
  a retarget node takes to start, so a respawned node never replays the sentence its
  predecessor died in.
- Everything else is VOLATILE: streams between long-running nodes, where a late joiner must
  not receive old data.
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
    """One topic of the graph: its name, message type, and QoS."""

    name: str
    msgtype: str  # ROS 2 type name, e.g. "std_msgs/msg/String"
    reliable: bool
    depth: int
    publisher: str
    description: str
    transient_local: bool = False  # late-matching readers get the retained samples
    lifespan_s: float = 0.0  # retained samples expire after this long [s]; 0 = never

    @property
    def qos_summary(self) -> str:
        """e.g. 'RELIABLE, KEEP_LAST 10, TRANSIENT_LOCAL, lifespan 10 s' (the README's)."""
        out = [
            "RELIABLE" if self.reliable else "BEST_EFFORT",
            f"KEEP_LAST {self.depth}",
            "TRANSIENT_LOCAL" if self.transient_local else "VOLATILE",
        ]
        if self.lifespan_s:
            out.append(f"lifespan {self.lifespan_s:g} s")
        return ", ".join(out)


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
            100,
            "robostar_asr, say.py",
            "one sentence per message",
            transient_local=True,
            lifespan_s=10.0,
        ),
        Topic(
            "/robostar/sign_tokens",
            "robostar_msgs/msg/SignTokens",
            True,
            100,
            "robostar_generator",
            "multi-scale part-wise FSQ tokens (streamed chunks)",
            transient_local=True,
            lifespan_s=2.0,
        ),
        Topic(
            "/robostar/motion",
            "robostar_msgs/msg/MotionClip",
            True,
            5,
            "user / replay",
            "a 133-D motion clip to play on the robot without the generator",
            transient_local=True,
            lifespan_s=10.0,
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
            "/hand_left/joint_commands",
            "sensor_msgs/msg/JointState",
            False,
            10,
            "hardware bridge",
            "Wuji left hand driver targets finger{1..5}_joint{1..4} [rad]",
        ),
        Topic(
            "/hand_left/joint_states",
            "sensor_msgs/msg/JointState",
            False,
            10,
            "Wuji left hand driver",
            "measured left hand joints (1 kHz) [rad]",
        ),
        Topic(
            "/hand_right/joint_commands",
            "sensor_msgs/msg/JointState",
            False,
            10,
            "hardware bridge",
            "Wuji right hand driver targets finger{1..5}_joint{1..4} [rad]",
        ),
        Topic(
            "/hand_right/joint_states",
            "sensor_msgs/msg/JointState",
            False,
            10,
            "Wuji right hand driver",
            "measured right hand joints (1 kHz) [rad]",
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
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    t = TOPICS[topic]
    kwargs: dict[str, Any] = {}
    if t.lifespan_s:
        kwargs["lifespan"] = Duration(nanoseconds=int(t.lifespan_s * 1e9))
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=t.depth,
        reliability=ReliabilityPolicy.RELIABLE if t.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if t.transient_local else DurabilityPolicy.VOLATILE
        ),
        **kwargs,
    )
