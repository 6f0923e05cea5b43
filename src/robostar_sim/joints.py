"""Joint groups of the G1 + Wuji-hand robot, and the per-group defaults that go with them.

Every joint is handled BY NAME: the group of a joint is read from its name (Unitree / MuJoCo
Menagerie G1 naming `left_shoulder_pitch_joint`, ...; Wuji naming
`{side}_finger{1..5}_joint{1..4}`).

Gains and armatures are the controller's (sources at :data:`DEFAULT_GAINS`). Joint limits are
not here: velocity and torque limits come from the one table in :mod:`robostar_core.robot`
(the simulator and the bridge clamp a reference's speed to its ``command_velocity`` column),
position limits from the loaded MJCF.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from robostar_sim.exceptions import UnknownJointError

__all__ = [
    "DEFAULT_GAINS",
    "GROUPS",
    "GroupDefaults",
    "group_of",
    "group_values",
]


@dataclass(frozen=True)
class GroupDefaults:
    """Defaults of one joint group.

    Attributes:
        kp: Proportional gain [N·m/rad].
        kd: Derivative gain [N·m·s/rad].
        min_armature: Smallest armature [kg·m²] the simulator allows (reflected rotor inertia; keeps
            the explicit 500 Hz PD loop stable on light links). G1: the rotor inertias used by
            public G1 models (5020 motor 0.0036, 4010 motor 0.00425, 7520 motor 0.0102); Wuji:
            the vendor MJCF armature (0.0005 joint1, 0.0002 others).
    """

    kp: float
    kd: float
    min_armature: float


# Gains, with their reasoning. Stiffness values follow the public G1 deployment configs; damping
# was raised where the fixed-stand robot rang in simulation (a 0.5 rad step of one joint must settle
# to < 2 deg within 0.5 s with < 25 % overshoot: tests/sim/test_sim.py).
# * waist: kp 300 (the G1 config of the rl_sar deployment framework), kd 10 instead of its 3: the
#   torso + arms (~0.7 kg·m² about the waist pitch axis) otherwise swing at ζ ≈ 0.1 and the whole
#   upper body wobbles whenever an arm moves; ζ ≈ 0.35 with kd 10.
# * shoulder: kp 100 (rl_sar G1 config), kd 3 (its 2 gave ζ ≈ 0.2 with the ~0.25 kg·m² arm).
# * elbow: kp 50, kd 2 (rl_sar G1 config: 50 / 2).
# * wrist roll: kp 40, kd 1.0 (Unitree's G1 low-level example arm gains, 40 / 1).
# * wrist pitch / yaw: kp 20, kd 0.5 — rl_sar uses 20 / 1; the motors saturate at 5 N·m, so kp 20
#   reaches the limit at 0.25 rad error; with the ~0.003 kg·m² hand about the wrist, kd 0.5 is
#   close to critical damping.
# * legs: kp 100 / kd 2 (hip, knee), 40 / 1 (ankle) — Unitree G1 examples; with the fixed pelvis
#   they only need to hang still.
# * fingers: kp 0.6 (joints 1-2) and 0.3 (joints 3-4) — the vendor's Wuji MJCF position servos
#   span kp 0.18-0.69, kv 0.008-0.031; we take the upper end for the proximal joints (they carry
#   the finger) and the middle for the distal ones. Damping for ζ ≈ 1 on each joint's inertia
#   (armature + the links it carries, from the mass matrix at q = 0): joint 1 ~0.00072 kg·m² ->
#   kd 0.04 (the vendor-range 0.02 gave ζ ≈ 0.6, and the fingers overshot their references'
#   speed by up to 1.3x when catching up), joint 2 0.0004-0.0007 -> 0.03, joints 3-4 ~0.0002 ->
#   0.01 (ζ ≈ 0.9 already).
# The Unitree arm_sdk example uses kp 60 / kd 1.5 on every arm joint; `kp_scale` / `kd_scale` of
# the simulator and the bridge scale all of these at once.
_G = GroupDefaults  # columns: kp, kd, min_armature
DEFAULT_GAINS: dict[str, GroupDefaults] = {
    "hip": _G(100.0, 2.0, 0.0102),
    "knee": _G(100.0, 2.0, 0.0251),
    "ankle": _G(40.0, 1.0, 0.0072),
    "waist_yaw": _G(300.0, 10.0, 0.0102),
    "waist_roll_pitch": _G(300.0, 10.0, 0.0072),
    "shoulder": _G(100.0, 3.0, 0.0036),
    "elbow": _G(50.0, 2.0, 0.0036),
    "wrist_roll": _G(40.0, 1.0, 0.0036),
    "wrist_pitch_yaw": _G(20.0, 0.5, 0.00425),
    "finger_joint1": _G(0.6, 0.04, 0.0005),
    "finger_joint2": _G(0.6, 0.03, 0.0002),
    "finger_joint3": _G(0.3, 0.01, 0.0002),
    "finger_joint4": _G(0.3, 0.01, 0.0002),
}

# (pattern, group) checked in order; the first match wins.
_GROUP_PATTERNS: tuple[tuple[re.Pattern[str], str], ...] = (
    (re.compile(r"finger\d_joint1"), "finger_joint1"),
    (re.compile(r"finger\d_joint2"), "finger_joint2"),
    (re.compile(r"finger\d_joint3"), "finger_joint3"),
    (re.compile(r"finger\d_joint4"), "finger_joint4"),
    (re.compile(r"hip_(pitch|roll|yaw)"), "hip"),
    (re.compile(r"knee"), "knee"),
    (re.compile(r"ankle"), "ankle"),
    (re.compile(r"waist_yaw"), "waist_yaw"),
    (re.compile(r"waist_(roll|pitch)"), "waist_roll_pitch"),
    (re.compile(r"shoulder"), "shoulder"),
    (re.compile(r"elbow"), "elbow"),
    (re.compile(r"wrist_roll"), "wrist_roll"),
    (re.compile(r"wrist_(pitch|yaw)"), "wrist_pitch_yaw"),
)

GROUPS: tuple[str, ...] = tuple(DEFAULT_GAINS)


def group_of(name: str) -> str:
    """Joint group of a joint, read from its name (e.g. ``"left_elbow_joint" -> "elbow"``).

    Raises:
        UnknownJointError: The name matches no G1 / Wuji joint pattern.
    """
    for pattern, group in _GROUP_PATTERNS:
        if pattern.search(name):
            return group
    raise UnknownJointError(name, GROUPS)


def group_values(names: list[str] | tuple[str, ...], field: str) -> np.ndarray:
    """One :class:`GroupDefaults` field for each joint name, shape (n,)."""
    return np.array([getattr(DEFAULT_GAINS[group_of(n)], field) for n in names], dtype=np.float64)
