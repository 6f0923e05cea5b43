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
    differing byte must therefore lie in a padding gap: a run of zeros on the rosbags side,
    shorter than some alignment a in (2, 4, 8), that ends on an offset (relative to the body
    after the 4-byte encapsulation header) divisible by a. The uninitialised bytes may be zero
    by chance, so a gap can hold equal bytes too; anything else is a real difference.
    """
    assert len(rclpy_bytes) == len(rosbags_bytes)
    assert rclpy_bytes[:4] == rosbags_bytes[:4], "encapsulation header differs"
    i, n = 0, len(rclpy_bytes)
    while i < n:
        if rclpy_bytes[i] == rosbags_bytes[i]:
            i += 1
            continue
        start = i
        gap_end = None
        for a in (2, 4, 8):
            end = 4 + -(-(i + 1 - 4) // a) * a  # first a-aligned offset after the byte at i
            if end - start < a and end <= n and set(rosbags_bytes[start:end]) == {0}:
                gap_end = end
                break
        assert gap_end is not None, (
            f"byte {start} differs ({rclpy_bytes[start]} vs {rosbags_bytes[start]}) "
            "and is not alignment padding"
        )
        i = gap_end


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
        elif isinstance(getattr(obj, field), list):  # string[]: a list in rosbags too
            v = list(v)
        elif hasattr(v, "typecode") or isinstance(v, list | np.ndarray):
            v = np.asarray(v, dtype=getattr(obj, field).dtype)
        kwargs[field] = v
    built = cls(**kwargs)
    assert_same_cdr(rclpy_bytes, bytes(ts.serialize_cdr(built, msgtype)))

    # and rclpy reads rosbags' bytes back to an equal message
    assert deserialize_message(bytes(ts.serialize_cdr(built, msgtype)), type(msg)) == msg


def test_padding_comparison_accepts_any_garbage_in_padding_and_nothing_else() -> None:
    """The helper itself: a 9-byte string, 3 padding bytes, a uint32 (CDR body offsets)."""
    hdr = b"\x00\x01\x00\x00"
    string = b"\x09\x00\x00\x00robostar\x00"
    ros = hdr + string + b"\x00\x00\x00" + b"\x07\x00\x00\x00"
    for pad in (b"\xa2\x3c\xf7", b"\xa2\x00\xf7", b"\x00\x00\xf7", b"\xa2\x00\x00"):
        assert_same_cdr(hdr + string + pad + b"\x07\x00\x00\x00", ros)  # partly zero by chance
    for bad in (
        hdr + string + b"\x00\x00\x00" + b"\x08\x00\x00\x00",  # the uint32 differs
        hdr + string.replace(b"star", b"staR") + b"\x00\x00\x00" + b"\x07\x00\x00\x00",
    ):
        with pytest.raises(AssertionError):
            assert_same_cdr(bad, ros)
