"""The one motion format: 133-D SMPL-X layout, ``Motion``, resampling, normalisation, FK.

numpy only; the optional ``fk.SmplxSkeleton`` backend imports torch and smplx lazily.
"""

from robostar_generator.motion import layout
from robostar_generator.motion.errors import (
    EmptyMotionError,
    InvalidFpsError,
    MotionError,
    MotionShapeError,
    NonFiniteMotionError,
    NormalizerError,
    SkeletonModelError,
    UnknownJointError,
)
from robostar_generator.motion.fk import (
    METRIC_BODY_NAMES,
    SKELETON_JOINT_NAMES,
    BuiltinSkeleton,
    FKResult,
    SmplxSkeleton,
)
from robostar_generator.motion.motion import Motion
from robostar_generator.motion.normalize import Normalizer
from robostar_generator.motion.resample import resample, resample_array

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
    "SmplxSkeleton",
    "UnknownJointError",
    "layout",
    "resample",
    "resample_array",
]
