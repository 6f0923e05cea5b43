"""Fully populated sample messages: every field set to a non-default value."""

from __future__ import annotations

from builtin_interfaces.msg import Time
from robostar_msgs.msg import AudioChunk, MotionClip, PipelineEvent, SignTokens
from sensor_msgs.msg import JointState
from std_msgs.msg import Header


def header(frame: str = "robostar") -> Header:
    return Header(stamp=Time(sec=1765500000, nanosec=123456789), frame_id=frame)


def sign_tokens() -> SignTokens:
    lengths = [3, 5, 10, 20]
    n = sum(lengths)
    return SignTokens(
        header=header(),
        utterance_id="gen-0007",
        text="Where is the library? Ünïcode ok.",
        model_id="robostar-default@1a2b3c4d",
        motion_fps=24.0,
        frames_per_token=4,
        body_vocab_size=96,
        hand_vocab_size=192,
        scale_divisors=[8, 4, 2, 1],
        scale_lengths=lengths,
        finest_length=20,
        finest_available=17,
        complete=False,
        body_tokens=[i % 96 for i in range(n)],
        left_hand_tokens=[(7 * i) % 192 for i in range(n)],
        right_hand_tokens=[191 - (i % 192) for i in range(n)],
        spelled_words=["Zoë", "42"],
        spelled_at_frames=[12, 80],
    )


def motion_clip() -> MotionClip:
    T = 6
    return MotionClip(
        header=header(),
        utterance_id="clip-3",
        text="HELLO WORLD",
        fps=24.0,
        num_frames=T,
        dim=133,
        data=[0.001 * i - 0.2 for i in range(T * 133)],
    )


def audio_chunk() -> AudioChunk:
    return AudioChunk(
        header=header("mic0"),
        sample_rate=16000,
        channels=2,
        samples=[(-32768 + 257 * i) % 65536 - 32768 for i in range(640)],
    )


def pipeline_event() -> PipelineEvent:
    return PipelineEvent(
        header=header(),
        utterance_id="gen-0007",
        stage="retarget",
        state=PipelineEvent.FAILED,
        text="hello",
        detail="qp residual 0.03 m",
    )


def joint_state() -> JointState:
    names = ["left_elbow_joint", "right_elbow_joint", "left_finger1_joint1"]
    return JointState(
        header=header("pelvis"),
        name=names,
        position=[0.1, -0.25, 1.5],
        velocity=[0.0, 0.5, -2.0],
        effort=[1.0, -3.5, 0.01],
    )


ALL = {
    "SignTokens": sign_tokens,
    "MotionClip": motion_clip,
    "AudioChunk": audio_chunk,
    "PipelineEvent": pipeline_event,
    "JointState": joint_state,
}
