"""G1 motor slots: Unitree SDK motor index <-> joint name (29-DoF G1, rev 1.0 naming).

`LowCmd_` / `LowState_` carry 35 motor slots; the 29-DoF G1 uses 0-28 in the order below (left
leg, right leg, waist, left arm, right arm). On `rt/arm_sdk` slot 29 (a slot no motor uses) carries
the blend weight in its `q` field: 0 = Unitree's own controller, 1 = the arm_sdk command.
"""

from __future__ import annotations

from typing import Final

__all__ = [
    "ARM_SDK_JOINTS",
    "ARM_SDK_WEIGHT_SLOT",
    "G1_MOTOR_NAMES",
    "motor_index",
]

_LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
_ARM = (
    "shoulder_pitch",
    "shoulder_roll",
    "shoulder_yaw",
    "elbow",
    "wrist_roll",
    "wrist_pitch",
    "wrist_yaw",
)
G1_MOTOR_NAMES: Final[tuple[str, ...]] = (
    *(f"left_{j}_joint" for j in _LEG),
    *(f"right_{j}_joint" for j in _LEG),
    "waist_yaw_joint",
    "waist_roll_joint",
    "waist_pitch_joint",
    *(f"left_{j}_joint" for j in _ARM),
    *(f"right_{j}_joint" for j in _ARM),
)
ARM_SDK_WEIGHT_SLOT: Final = 29
# Joints the arm_sdk overlay takes (waist + both arms, motor 12-28); the legs stay with Unitree's
# balance controller.
ARM_SDK_JOINTS: Final[tuple[str, ...]] = G1_MOTOR_NAMES[12:]

_INDEX = {name: i for i, name in enumerate(G1_MOTOR_NAMES)}


def motor_index(name: str) -> int | None:
    """Motor slot of a G1 joint, or None for joints that are not G1 motors (hand joints)."""
    return _INDEX.get(name)
