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
    "make_lowcmd",
    "make_lowstate",
    "pack_lowcmd",
    "pack_lowstate",
]

NUM_MOTORS = 35
LOWCMD_FORMAT = "<2B2x" + "B3x5fI" * NUM_MOTORS + "5I"  # 1004 bytes
LOWSTATE_FORMAT = "<2I2B2xI" + "13fh2x" + "B3x4f2hf7I" * NUM_MOTORS + "40B5I"  # 2092 bytes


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


def make_lowcmd() -> LowCmd_:
    """A zeroed `LowCmd_` (every motor disabled)."""
    return LowCmd_()


def make_lowstate() -> LowState_:
    """A zeroed `LowState_`."""
    return LowState_()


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


def pack_lowcmd(cmd: LowCmd_) -> bytes:
    """`LowCmd_` packed as its C struct (1004 bytes, crc field last)."""
    values: list[float | int] = [cmd.mode_pr, cmd.mode_machine]
    for m in cmd.motor_cmd:
        values += [m.mode, m.q, m.dq, m.tau, m.kp, m.kd, m.reserve]
    values += [*cmd.reserve, cmd.crc]
    return struct.pack(LOWCMD_FORMAT, *values)


def pack_lowstate(state: LowState_) -> bytes:
    """`LowState_` packed as its C struct (2092 bytes, crc field last)."""
    imu = state.imu_state
    values: list[float | int] = [*state.version, state.mode_pr, state.mode_machine, state.tick]
    values += [*imu.quaternion, *imu.gyroscope, *imu.accelerometer, *imu.rpy, imu.temperature]
    for m in state.motor_state:
        values += [m.mode, m.q, m.dq, m.ddq, m.tau_est, *m.temperature, m.vol]
        values += [*m.sensor, m.motorstate, *m.reserve]
    values += [*state.wireless_remote, *state.reserve, state.crc]
    return struct.pack(LOWSTATE_FORMAT, *values)


def lowcmd_crc(cmd: LowCmd_) -> int:
    """The CRC the robot expects in `cmd.crc`."""
    return _crc_of_packed(pack_lowcmd(cmd))


def lowstate_crc(state: LowState_) -> int:
    """The CRC of a `LowState_` (the robot fills it; the fake robot does too)."""
    return _crc_of_packed(pack_lowstate(state))
