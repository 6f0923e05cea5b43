"""unitree_hg IDL types and the CRC the robot checks."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from robostar_sim.unitree_hg import (
    LowCmd_,
    LowState_,
    crc32_mpeg2,
    lowcmd_crc,
    lowstate_crc,
    pack_lowcmd,
    pack_lowstate,
)


def unitree_crc32_core(words: list[int]) -> int:
    """Unitree's published word-wise algorithm (unitree_sdk2 `crc32_core`), transcribed: for each
    32-bit word, MSB first: shift the register, xor the polynomial if the bit shifted out was 1,
    and xor it again if the data bit is 1."""
    crc = 0xFFFFFFFF
    for data in words:
        bit = 1 << 31
        for _ in range(32):
            top = crc & 0x80000000
            crc = (crc << 1) & 0xFFFFFFFF
            if top:
                crc ^= 0x04C11DB7
            if data & bit:
                crc ^= 0x04C11DB7
            bit >>= 1
    return crc


def test_crc_standard_check_value() -> None:
    assert crc32_mpeg2(b"123456789") == 0x0376E6E7  # CRC-32/MPEG-2 catalogue check value


def test_crc_hand_computed_vector() -> None:
    """One word 0xFFFFFFFF from the initial register 0xFFFFFFFF: at every bit the register's top
    bit and the data bit are both 1, so the polynomial is xored twice (= not at all) and the
    register only shifts left; after 32 shifts it is 0."""
    assert unitree_crc32_core([0xFFFFFFFF]) == 0
    assert crc32_mpeg2(b"\xff\xff\xff\xff") == 0
    # one zero word: the first bit xors the polynomial into 0xFFFFFFFE
    assert unitree_crc32_core([0]) == crc32_mpeg2(b"\x00\x00\x00\x00")


def test_crc_matches_unitree_word_algorithm_on_random_data() -> None:
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 250):
        words = [int(w) for w in rng.integers(0, 2**32, size=n, dtype=np.uint64)]
        assert crc32_mpeg2(struct.pack(f">{n}I", *words)) == unitree_crc32_core(words)


def test_lowcmd_packing_and_crc_excludes_the_crc_field() -> None:
    cmd = LowCmd_()
    assert len(pack_lowcmd(cmd)) == 1004
    cmd.mode_machine = 5
    cmd.motor_cmd[15].mode = 1
    cmd.motor_cmd[15].q = 0.25
    cmd.motor_cmd[29].q = 1.0
    packed = pack_lowcmd(cmd)
    words = list(struct.unpack("<251I", packed))
    expected = unitree_crc32_core(words[:-1])
    assert lowcmd_crc(cmd) == expected
    cmd.crc = 123
    assert lowcmd_crc(cmd) == expected  # the crc field itself is not covered
    cmd.motor_cmd[15].kp = 60.0
    assert lowcmd_crc(cmd) != expected  # any other field is


def test_lowstate_packing_and_crc() -> None:
    state = LowState_()
    assert len(pack_lowstate(state)) == 2092
    state.mode_machine = 5
    state.motor_state[3].q = -0.5
    words = list(struct.unpack("<523I", pack_lowstate(state)))
    assert lowstate_crc(state) == unitree_crc32_core(words[:-1])


def test_wire_type_names_are_the_robots() -> None:
    assert LowCmd_.__idl__.idl_transformed_typename == "unitree_hg::msg::dds_::LowCmd_"
    assert LowState_.__idl__.idl_transformed_typename == "unitree_hg::msg::dds_::LowState_"


@pytest.mark.parametrize("cls", [LowCmd_, LowState_])
def test_cdr_round_trip(cls) -> None:
    msg = cls()
    msg.mode_machine = 7
    msg.crc = 0xDEADBEEF
    back = cls.deserialize(msg.serialize())
    assert back == msg


def _random_lowcmd(rng: np.random.Generator) -> LowCmd_:
    cmd = LowCmd_()
    cmd.mode_pr, cmd.mode_machine = 1, int(rng.integers(0, 256))
    for k, m in enumerate(cmd.motor_cmd):
        m.mode = int(rng.integers(0, 2))
        m.q, m.dq, m.tau, m.kp, m.kd = (float(np.float32(x)) for x in rng.normal(size=5))
        m.reserve = k
    cmd.reserve = [int(x) for x in rng.integers(0, 2**32, size=4, dtype=np.uint64)]
    cmd.crc = lowcmd_crc(cmd)
    return cmd


def _random_lowstate(rng: np.random.Generator) -> LowState_:
    state = LowState_()
    state.version, state.mode_pr, state.mode_machine, state.tick = [3, 4], 0, 5, 123456
    imu = state.imu_state
    imu.quaternion = [float(np.float32(x)) for x in rng.normal(size=4)]
    imu.rpy, imu.temperature = [0.5, -0.25, 0.125], -7
    for k, m in enumerate(state.motor_state):
        m.mode, m.q, m.dq, m.tau_est = k % 3, float(np.float32(rng.normal())), 0.5, -1.5
        m.temperature, m.vol, m.sensor, m.motorstate = [k, -k], 24.0, [k, 2 * k], k
        m.reserve = [k, k + 1, k + 2, k + 3]
    state.wireless_remote = bytes(range(40))
    state.crc = lowstate_crc(state)
    return state


@pytest.mark.parametrize("make", [_random_lowcmd, _random_lowstate])
def test_fast_cdr_path_is_byte_identical_to_cyclone(make) -> None:
    rng = np.random.default_rng(1)
    for _ in range(3):
        msg = make(rng)
        cls = type(msg)
        generic = cls.__idl__.serialize(msg)  # Cyclone's own serializer
        assert msg.serialize() == generic
        assert cls.deserialize(generic) == cls.__idl__.deserialize(generic)
        # XCDR2 is not fast-pathed: it goes through Cyclone and still round-trips
        assert cls.deserialize(msg.serialize(use_version_2=True)) == msg
