"""The robot every stage shares: the embedded G1 + Wuji-hand MJCF and one joint-limit table.

Joints are named as in the Unitree G1 description (``unitree_ros`` ``g1_29dof.urdf``, MuJoCo
Menagerie ``unitree_g1``: ``left_shoulder_pitch_joint``, ...) and the Wuji hand
(``{side}_finger{1..5}_joint{1..4}``, finger1 = thumb). Every consumer looks a joint up **by
name**; joint position limits come from the loaded MJCF itself.

The table (:func:`joint_limit`), one row per joint, three columns:

* ``velocity`` [rad/s]: the vendor maximum. G1: ``<limit velocity>`` of ``g1_29dof.urdf``
  (hips 32, knees 20, ankles 30, waist yaw 32, waist roll/pitch 37, shoulders, elbows and
  wrist roll 37, wrist pitch/yaw 22). Wuji: the vendor URDF (thumb joints 1-4: 8.587, 11.1,
  12.863, 13.578; fingers 2-5: 8.203, 8.115, 12.863, 13.578). The retargeting QP limits
  joint velocity to this.
* ``torque`` [N m]: used only where an MJCF has no ``actuatorfrcrange`` (the model's own
  range always wins). G1 rev 1.0 motors as in MuJoCo Menagerie ``unitree_g1`` (hip 88,
  knee 139, ankle 50, waist yaw 88, waist roll/pitch 50, shoulder / elbow / wrist roll 25,
  wrist pitch/yaw 5). Wuji: the smallest ``actuatorfrcrange`` over the five fingers of each
  joint index in the vendor MJCF (0.4452, 0.1798, 0.1888, 0.1468), so a fallback never
  exceeds any finger's real limit.
* ``command_velocity`` [rad/s]: the safety limit the simulator and the hardware bridge clamp
  a reference's velocity to, at most ``velocity``. G1: a project choice well under the vendor
  maximum (legs 5, waist 3, shoulders and elbows 10, wrists 12), because a fixed-stand signing
  robot never needs more and a runaway reference should move slowly. Wuji:
  ``WUJI_COMMAND_HEADROOM`` (0.8) x the vendor maximum of the slowest finger for each joint
  index. The fingers' references are planned at this speed (not at the vendor maximum, see
  ``robostar_retarget.robot``): a position loop that follows a reference moving at exactly the
  motor's maximum overshoots it whenever it has to catch up, so a reference needs headroom for
  the measured joint to stay under the vendor limit.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np

from robostar_core.errors import UnknownJointError

__all__ = [
    "EMBEDDED_MJCF",
    "EMBEDDED_SCENE",
    "WUJI_COMMAND_HEADROOM",
    "JointLimit",
    "UnknownJointError",
    "joint_limit",
    "limit_vector",
]

EMBEDDED_MJCF: Final = Path(__file__).resolve().parent / "assets" / "g1_wuji" / "g1_wuji.xml"
"""The G1 (rev 1.0) upper body on a stand with two Wuji-style 20-DoF hands (kinematics)."""
EMBEDDED_SCENE: Final = EMBEDDED_MJCF.with_name("scene.xml")
"""The same robot with motors, floor and lights: what the simulator loads."""


@dataclass(frozen=True)
class JointLimit:
    """One row of the table; see the module docstring for the sources.

    Attributes:
        velocity: Vendor maximum joint speed [rad/s] (the retargeting QP's limit).
        torque: Torque limit [N m] where the MJCF has no ``actuatorfrcrange``.
        command_velocity: Safety limit on a reference's speed [rad/s] in the simulator and the
            bridge; ``0 < command_velocity <= velocity``.
    """

    velocity: float
    torque: float
    command_velocity: float


_L = JointLimit
_G1: Final[dict[str, JointLimit]] = {
    "hip_pitch": _L(32.0, 88.0, 5.0),
    "hip_roll": _L(32.0, 88.0, 5.0),
    "hip_yaw": _L(32.0, 88.0, 5.0),
    "knee": _L(20.0, 139.0, 5.0),
    "ankle_pitch": _L(30.0, 50.0, 5.0),
    "ankle_roll": _L(30.0, 50.0, 5.0),
    "waist_yaw": _L(32.0, 88.0, 3.0),
    "waist_roll": _L(37.0, 50.0, 3.0),
    "waist_pitch": _L(37.0, 50.0, 3.0),
    "shoulder_pitch": _L(37.0, 25.0, 10.0),
    "shoulder_roll": _L(37.0, 25.0, 10.0),
    "shoulder_yaw": _L(37.0, 25.0, 10.0),
    "elbow": _L(37.0, 25.0, 10.0),
    "wrist_roll": _L(37.0, 25.0, 12.0),
    "wrist_pitch": _L(22.0, 5.0, 12.0),
    "wrist_yaw": _L(22.0, 5.0, 12.0),
}
_WUJI_VELOCITY: Final = {
    1: (8.587, 11.1, 12.863, 13.578),
    **{f: (8.203, 8.115, 12.863, 13.578) for f in range(2, 6)},
}
_WUJI_TORQUE: Final = (0.4452, 0.1798, 0.1888, 0.1468)
WUJI_COMMAND_HEADROOM: Final = 0.8
"""Wuji ``command_velocity`` as a fraction of the slowest finger's vendor maximum (a project
choice: at 1.0 the simulated fingers exceeded the vendor maximum in ~3 % of control steps, at
0.8 in ~0.2 %, contacts off; fingerspelling 4 letters/s needs ~6 rad/s, 0.8 x 8.115 = 6.5)."""
_WUJI_COMMAND_VELOCITY: Final = tuple(
    WUJI_COMMAND_HEADROOM * min(v[j] for v in _WUJI_VELOCITY.values()) for j in range(4)
)
_G1_NAME: Final = re.compile(r"^(?:(?:left|right)_)?([a-z_]+?)_joint$")
_WUJI_NAME: Final = re.compile(r"(?:^|_)finger([1-5])_joint([1-4])$")


def joint_limit(name: str) -> JointLimit:
    """The table's row for a joint, by name.

    Raises:
        UnknownJointError: the name is neither a G1 nor a Wuji-hand joint.
    """
    m = _WUJI_NAME.search(name)
    if m:
        f, j = int(m.group(1)), int(m.group(2)) - 1
        return JointLimit(_WUJI_VELOCITY[f][j], _WUJI_TORQUE[j], _WUJI_COMMAND_VELOCITY[j])
    m = _G1_NAME.match(name)
    if m and m.group(1) in _G1:
        return _G1[m.group(1)]
    raise UnknownJointError(
        name,
        hint="expected a G1 joint (e.g. 'left_elbow_joint') or a Wuji hand joint "
        "('{side}_finger{1-5}_joint{1-4}')",
    )


def limit_vector(names: list[str] | tuple[str, ...], column: str) -> np.ndarray:
    """One column (``velocity``, ``torque`` or ``command_velocity``) for ``names``, (n,)."""
    if column not in JointLimit.__dataclass_fields__:
        raise ValueError(
            f"unknown column {column!r}; one of {list(JointLimit.__dataclass_fields__)}"
        )
    return np.array([getattr(joint_limit(n), column) for n in names], dtype=np.float64)
