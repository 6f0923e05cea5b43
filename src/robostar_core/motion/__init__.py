"""The one motion format: 133-D SMPL-X layout, ``Motion``, resampling, normalisation, FK.

numpy only; the SMPL-X-files backend (torch) is ``robostar.smplx_skeleton.SmplxSkeleton``.
"""

from robostar_core.motion import layout
from robostar_core.motion.errors import (
    EmptyMotionError,
    InvalidFpsError,
    MotionError,
    MotionShapeError,
    NonFiniteMotionError,
    NormalizerError,
    SkeletonModelError,
    UnknownJointError,
)
from robostar_core.motion.fk import (
    METRIC_BODY_NAMES,
    SKELETON_JOINT_NAMES,
    BuiltinSkeleton,
    FKResult,
)
from robostar_core.motion.motion import Motion
from robostar_core.motion.normalize import Normalizer
from robostar_core.motion.resample import resample, resample_array

__all__ = [
    "METRIC_BODY_NAMES",
    "SKELETON_JOINT_NAMES",
    "BuiltinSkeleton",
    "EmptyMotionError",
    "FKResult",
    "InvalidFpsError",
    "Motion",
    "MotionError",
    "MotionShapeError",
    "NonFiniteMotionError",
    "Normalizer",
    "NormalizerError",
    "SkeletonModelError",
    "UnknownJointError",
    "layout",
    "resample",
    "resample_array",
]
