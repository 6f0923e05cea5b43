"""robostar_retarget: human sign motion (133-D SMPL-X) -> G1 + 20-DoF hand joint references.

Importing this package must not import torch (the retarget node runs without it).

Public API:

- :func:`load_robot` -> (``mujoco.MjModel``, :class:`RobotSpec`): the embedded G1 (rev 1.0
  upper body on a stand) + two Wuji-style hands, or a user MJCF (path / ``MENAGERIE_ROOT``);
- :class:`Retargeter` (``retarget(motion) -> JointTrajectory``, ``retarget_frame``,
  ``reset(blend_from=...)``), :class:`RetargetConfig`, :class:`ArmIKConfig`,
  :class:`HandRetargetConfig`;
- :class:`JointTrajectory`, :class:`RetargetReport`; :mod:`metrics` (Table 6 rows).
"""

from robostar_retarget.arm import ArmIK, ArmIKConfig
from robostar_retarget.errors import (
    ConfigError,
    RetargetError,
    RobotModelError,
    TargetShapeError,
    UnknownJointError,
    UnknownSolverError,
)
from robostar_retarget.hand import HandModel, HandRetargetConfig, HandRetargeter
from robostar_retarget.retargeter import FrameResult, RetargetConfig, Retargeter
from robostar_retarget.robot import EMBEDDED_MJCF, RobotSpec, load_robot
from robostar_retarget.targets import ArmAnchors, HumanTargets, targets_from_fk
from robostar_retarget.trajectory import JointTrajectory, RetargetReport

__all__ = [
    "EMBEDDED_MJCF",
    "ArmAnchors",
    "ArmIK",
    "ArmIKConfig",
    "ConfigError",
    "FrameResult",
    "HandModel",
    "HandRetargetConfig",
    "HandRetargeter",
    "HumanTargets",
    "JointTrajectory",
    "RetargetConfig",
    "RetargetError",
    "RetargetReport",
    "Retargeter",
    "RobotModelError",
    "RobotSpec",
    "TargetShapeError",
    "UnknownJointError",
    "UnknownSolverError",
    "load_robot",
    "targets_from_fk",
]
