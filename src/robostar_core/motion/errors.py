"""Errors raised by :mod:`robostar_core.motion` (one base class, named subclasses)."""

from __future__ import annotations

from robostar_core.errors import RobostarCoreError, UnknownJointError  # noqa: F401 (one class)


class MotionError(RobostarCoreError):
    """Base class of every error raised by the motion package."""


class MotionShapeError(MotionError, ValueError):
    """An array does not have the expected shape (e.g. last dimension 133)."""


class NonFiniteMotionError(MotionError, ValueError):
    """An array holds NaN or infinite values."""


class InvalidFpsError(MotionError, ValueError):
    """A frame rate is not a finite positive number."""


class EmptyMotionError(MotionError, ValueError):
    """A motion or a list of motions has no frames."""


class NormalizerError(MotionError, ValueError):
    """Normalisation statistics are missing, inconsistent or used with the wrong shape."""


class SkeletonModelError(MotionError, RuntimeError):
    """A body model backend cannot be built (missing package or model files)."""


class FingerspellingError(MotionError, ValueError):
    """A word cannot be fingerspelled (no letter or digit) or the alphabet file is unusable."""
