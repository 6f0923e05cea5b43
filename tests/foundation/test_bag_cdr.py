"""A rosbags typestore built from the project's .msg files speaks the same CDR as rclpy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from tests.foundation import samples

MSG_DIR = Path(__file__).resolve().parents[2] / "msgs" / "robostar_msgs" / "msg"


def assert_same_cdr(rclpy_bytes: bytes, rosbags_bytes: bytes) -> None:
    """Byte equality up to CDR alignment padding.

    Fast-CDR (rclpy) leaves alignment padding uninitialised, rosbags writes zeros. Every
    differing run must therefore be zeros on the rosbags side, shorter than its alignment,
    and end on an offset (relative to the body after the 4-byte encapsulation header)
    aligned to the size of the primitive that follows; anything else is a real difference.
    """
    assert len(rclpy_bytes) == len(rosbags_bytes)
    assert rclpy_bytes[:4] == rosbags_bytes[:4], "encapsulation header differs"
    i, n = 0, len(rclpy_bytes)
    while i < n:
        if rclpy_bytes[i] == rosbags_bytes[i]:
            i += 1
            continue
        start = i
        while i < n and rclpy_bytes[i] != rosbags_bytes[i]:
            i += 1
        run = rosbags_bytes[start:i]
        assert set(run) == {0}, f"payload bytes differ at {start}..{i}"
        aligned = any((i - 4) % a == 0 and len(run) < a for a in (2, 4, 8))
        assert aligned, f"bytes {start}..{i} differ and are not alignment padding"


def project_typestore():
    ts = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in sorted(MSG_DIR.glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"robostar_msgs/msg/{f.stem}"))
    ts.register(types)
    return ts


@pytest.mark.parametrize("name", ["SignTokens", "MotionClip", "AudioChunk", "PipelineEvent"])
def test_rosbags_serializes_identical_cdr(name: str) -> None:
    ts = project_typestore()
    msg = samples.ALL[name]()
    rclpy_bytes = bytes(serialize_message(msg))
    msgtype = f"robostar_msgs/msg/{name}"

    # rclpy bytes -> rosbags object -> bytes again: identical
    obj = ts.deserialize_cdr(rclpy_bytes, msgtype)
    assert_same_cdr(rclpy_bytes, bytes(ts.serialize_cdr(obj, msgtype)))

    # a rosbags object built field by field serializes to exactly rclpy's bytes
    cls = ts.types[msgtype]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Header = ts.types["std_msgs/msg/Header"]
    kwargs = {}
    for field in cls.__dataclass_fields__:
        if field == "__msgtype__":
            continue
        v = getattr(msg, field)
        if field == "header":
            v = Header(stamp=Time(sec=v.stamp.sec, nanosec=v.stamp.nanosec), frame_id=v.frame_id)
        elif hasattr(v, "typecode") or isinstance(v, list | np.ndarray):
            v = np.asarray(v, dtype=getattr(obj, field).dtype)
        kwargs[field] = v
    built = cls(**kwargs)
    assert_same_cdr(rclpy_bytes, bytes(ts.serialize_cdr(built, msgtype)))

    # and rclpy reads rosbags' bytes back to an equal message
    assert deserialize_message(bytes(ts.serialize_cdr(built, msgtype)), type(msg)) == msg
