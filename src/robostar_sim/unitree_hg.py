"""Unitree G1 low-level DDS types (`unitree_hg`) and their CRC, in Cyclone DDS' Python IDL.

Field order and types follow Unitree's `unitree_sdk2_python` IDL (`unitree_hg/msg/dds_`). The IDL
type names are `unitree_hg.msg.dds_.LowCmd_` etc.; Cyclone DDS puts them on the wire as
`unitree_hg::msg::dds_::LowCmd_`, the names the robot's own DDS participants use, so the robot
accepts these samples.

The robot ignores a `LowCmd_` whose `crc` is wrong. The CRC (published algorithm, Unitree SDK) is
CRC-32/MPEG-2 (polynomial 0x04C11DB7, initial value 0xFFFFFFFF, no reflection, no final xor) over
the message packed as its C struct (little-endian, natural alignment; `'<2B2x' + 'B3x5fI'*35 +
'5I'` = 1004 bytes for `LowCmd_`), read as 32-bit little-endian words, each word fed most
significant bit first, excluding the final word (the crc field itself).

(No `from __future__ import annotations` here: Cyclone DDS resolves the field annotations at run
time and cannot resolve them as strings.)
"""

import struct
import zlib
from dataclasses import dataclass, field
from typing import Any

import cyclonedds.idl as idl
import cyclonedds.idl.annotations as annotate
import cyclonedds.idl.types as types

__all__ = [
    "LOWCMD_FORMAT",
    "LOWSTATE_FORMAT",
    "NUM_MOTORS",
    "IMUState_",
    "LowCmd_",
    "LowState_",
    "MotorCmd_",
    "MotorState_",
    "crc32_mpeg2",
    "lowcmd_crc",
    "lowstate_crc",
    "pack_lowcmd",
    "pack_lowstate",
]

NUM_MOTORS = 35
LOWCMD_FORMAT = "<2B2x" + "B3x5fI" * NUM_MOTORS + "5I"  # 1004 bytes
LOWSTATE_FORMAT = "<2I2B2xI" + "13fh2x" + "B3x4f2hf7I" * NUM_MOTORS + "40B5I"  # 2092 bytes

# The XCDR1 wire layout differs from the C struct: CDR aligns each primitive to its size relative
# to the stream, not to the enclosing struct, so the first motor's `mode` byte follows
# `mode_machine` (LowCmd_) / the IMU temperature (LowState_) with 1 pad byte instead of 3.
_CDR1_LE = b"\x00\x01\x00\x00"  # encapsulation: CDR, little endian
_LOWCMD_CDR = "<2B" + "Bx5fI" + "B3x5fI" * (NUM_MOTORS - 1) + "5I"  # 1000 bytes
_LOWSTATE_CDR = "<2I2B2xI13fh" + "Bx4f2hf7I" + "B3x4f2hf7I" * (NUM_MOTORS - 1) + "40B5I"  # 2088


@dataclass
@annotate.final
@annotate.autoid("sequential")
class MotorCmd_(idl.IdlStruct, typename="unitree_hg.msg.dds_.MotorCmd_"):  # noqa: N801 (vendor IDL name)
    """One motor command: mode (1 = enable), q [rad], dq [rad/s], tau [N·m], kp, kd."""

    mode: types.uint8 = 0
    q: types.float32 = 0.0
    dq: types.float32 = 0.0
    tau: types.float32 = 0.0
    kp: types.float32 = 0.0
    kd: types.float32 = 0.0
    reserve: types.uint32 = 0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class LowCmd_(idl.IdlStruct, typename="unitree_hg.msg.dds_.LowCmd_"):  # noqa: N801 (vendor IDL name)
    """Low-level command of the 35 motor slots (`rt/lowcmd`, and `rt/arm_sdk` for the overlay)."""

    mode_pr: types.uint8 = 0
    mode_machine: types.uint8 = 0
    motor_cmd: types.array[MotorCmd_, NUM_MOTORS] = field(
        default_factory=lambda: [MotorCmd_() for _ in range(NUM_MOTORS)]
    )
    reserve: types.array[types.uint32, 4] = field(default_factory=lambda: [0, 0, 0, 0])
    crc: types.uint32 = 0

    def serialize(
        self, buffer: Any = None, endianness: Any = None, use_version_2: bool | None = None
    ) -> bytes:
        """XCDR1 little-endian bytes via one `struct.pack` (identical to Cyclone's generic
        serializer, ~15x faster: the bridge writes this at 500 Hz); other encodings: generic."""
        if buffer is not None or endianness is not None or use_version_2:
            return super().serialize(buffer, endianness, use_version_2)
        return _CDR1_LE + struct.pack(_LOWCMD_CDR, *_lowcmd_values(self))

    @classmethod
    def deserialize(
        cls, data: bytes, has_header: bool = True, use_version_2: bool | None = None
    ) -> "LowCmd_":
        """Inverse of :meth:`serialize` (fast path for XCDR1 little-endian, else generic)."""
        if not (has_header and use_version_2 is None and bytes(data[:4]) == _CDR1_LE):
            return super().deserialize(data, has_header=has_header, use_version_2=use_version_2)
        v = struct.unpack_from(_LOWCMD_CDR, data, 4)
        motors = [MotorCmd_(*v[2 + 7 * k : 9 + 7 * k]) for k in range(NUM_MOTORS)]
        return cls(v[0], v[1], motors, list(v[-5:-1]), v[-1])


@dataclass
@annotate.final
@annotate.autoid("sequential")
class MotorState_(idl.IdlStruct, typename="unitree_hg.msg.dds_.MotorState_"):  # noqa: N801 (vendor IDL name)
    """One motor's measured state: q [rad], dq [rad/s], ddq [rad/s²], tau_est [N·m], ..."""

    mode: types.uint8 = 0
    q: types.float32 = 0.0
    dq: types.float32 = 0.0
    ddq: types.float32 = 0.0
    tau_est: types.float32 = 0.0
    temperature: types.array[types.int16, 2] = field(default_factory=lambda: [0, 0])
    vol: types.float32 = 0.0
    sensor: types.array[types.uint32, 2] = field(default_factory=lambda: [0, 0])
    motorstate: types.uint32 = 0
    reserve: types.array[types.uint32, 4] = field(default_factory=lambda: [0, 0, 0, 0])


@dataclass
@annotate.final
@annotate.autoid("sequential")
class IMUState_(idl.IdlStruct, typename="unitree_hg.msg.dds_.IMUState_"):  # noqa: N801 (vendor IDL name)
    """Pelvis IMU: quaternion (w, x, y, z), gyroscope [rad/s], accelerometer [m/s²], rpy [rad]."""

    quaternion: types.array[types.float32, 4] = field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    gyroscope: types.array[types.float32, 3] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    accelerometer: types.array[types.float32, 3] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: types.array[types.float32, 3] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    temperature: types.int16 = 0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class LowState_(idl.IdlStruct, typename="unitree_hg.msg.dds_.LowState_"):  # noqa: N801 (vendor IDL name)
    """Low-level state (`rt/lowstate`); `mode_machine` must be echoed in every command."""

    version: types.array[types.uint32, 2] = field(default_factory=lambda: [0, 0])
    mode_pr: types.uint8 = 0
    mode_machine: types.uint8 = 0
    tick: types.uint32 = 0
    imu_state: IMUState_ = field(default_factory=IMUState_)
    motor_state: types.array[MotorState_, NUM_MOTORS] = field(
        default_factory=lambda: [MotorState_() for _ in range(NUM_MOTORS)]
    )
    wireless_remote: types.array[types.uint8, 40] = field(default_factory=lambda: bytes(40))
    reserve: types.array[types.uint32, 4] = field(default_factory=lambda: [0, 0, 0, 0])
    crc: types.uint32 = 0

    def serialize(
        self, buffer: Any = None, endianness: Any = None, use_version_2: bool | None = None
    ) -> bytes:
        """XCDR1 little-endian bytes via one `struct.pack` (identical to Cyclone's generic
        serializer, much faster); other encodings: generic."""
        if buffer is not None or endianness is not None or use_version_2:
            return super().serialize(buffer, endianness, use_version_2)
        return _CDR1_LE + struct.pack(_LOWSTATE_CDR, *_lowstate_values(self))

    @classmethod
    def deserialize(
        cls, data: bytes, has_header: bool = True, use_version_2: bool | None = None
    ) -> "LowState_":
        """Inverse of :meth:`serialize` (fast path for XCDR1 little-endian, else generic)."""
        if not (has_header and use_version_2 is None and bytes(data[:4]) == _CDR1_LE):
            return super().deserialize(data, has_header=has_header, use_version_2=use_version_2)
        v = struct.unpack_from(_LOWSTATE_CDR, data, 4)
        imu = IMUState_(list(v[5:9]), list(v[9:12]), list(v[12:15]), list(v[15:18]), v[18])
        motors = []
        for k in range(NUM_MOTORS):  # 15 values per motor
            m = v[19 + 15 * k : 34 + 15 * k]
            motors.append(
                MotorState_(*m[0:5], list(m[5:7]), m[7], list(m[8:10]), m[10], list(m[11:15]))
            )
        tail = 19 + 15 * NUM_MOTORS
        return cls(
            list(v[0:2]),
            v[2],
            v[3],
            v[4],
            imu,
            motors,
            bytes(v[tail : tail + 40]),
            list(v[tail + 40 : tail + 44]),
            v[tail + 44],
        )


# zlib's CRC-32 is the bit-reflected twin of CRC-32/MPEG-2 (same polynomial and initial value):
# reflecting every input byte and the 32-bit result, and undoing zlib's final xor, turns one into
# the other. This runs in C: ~10 µs for a LowCmd_ against ~3 ms for a Python bit loop at 500 Hz.
_REVERSE_BITS = bytes(int(f"{i:08b}"[::-1], 2) for i in range(256))


def _reverse32(x: int) -> int:
    return int(f"{x:032b}"[::-1], 2)


def crc32_mpeg2(data: bytes) -> int:
    """CRC-32/MPEG-2 of `data` (poly 0x04C11DB7, init 0xFFFFFFFF, MSB first, no final xor).

    The standard check value: ``crc32_mpeg2(b"123456789") == 0x0376E6E7``.
    """
    return _reverse32(zlib.crc32(bytes(data).translate(_REVERSE_BITS)) ^ 0xFFFFFFFF)


def _crc_of_packed(packed: bytes) -> int:
    """Unitree's CRC of a packed struct: all 32-bit LE words but the last, each MSB first."""
    n_words = len(packed) // 4 - 1
    words = struct.unpack(f"<{n_words}I", packed[: 4 * n_words])
    return crc32_mpeg2(struct.pack(f">{n_words}I", *words))


def _lowcmd_values(cmd: LowCmd_) -> list[float | int]:
    values: list[float | int] = [cmd.mode_pr, cmd.mode_machine]
    for m in cmd.motor_cmd:
        values += [m.mode, m.q, m.dq, m.tau, m.kp, m.kd, m.reserve]
    values += [*cmd.reserve, cmd.crc]
    return values


def _lowstate_values(state: LowState_) -> list[float | int]:
    imu = state.imu_state
    values: list[float | int] = [*state.version, state.mode_pr, state.mode_machine, state.tick]
    values += [*imu.quaternion, *imu.gyroscope, *imu.accelerometer, *imu.rpy, imu.temperature]
    for m in state.motor_state:
        values += [m.mode, m.q, m.dq, m.ddq, m.tau_est, *m.temperature, m.vol]
        values += [*m.sensor, m.motorstate, *m.reserve]
    values += [*state.wireless_remote, *state.reserve, state.crc]
    return values


def pack_lowcmd(cmd: LowCmd_) -> bytes:
    """`LowCmd_` packed as its C struct (1004 bytes, crc field last)."""
    return struct.pack(LOWCMD_FORMAT, *_lowcmd_values(cmd))


def pack_lowstate(state: LowState_) -> bytes:
    """`LowState_` packed as its C struct (2092 bytes, crc field last)."""
    return struct.pack(LOWSTATE_FORMAT, *_lowstate_values(state))


def lowcmd_crc(cmd: LowCmd_) -> int:
    """The CRC the robot expects in `cmd.crc`."""
    return _crc_of_packed(pack_lowcmd(cmd))


def lowstate_crc(state: LowState_) -> int:
    """The CRC of a `LowState_` (the robot fills it; the fake robot does too)."""
    return _crc_of_packed(pack_lowstate(state))
