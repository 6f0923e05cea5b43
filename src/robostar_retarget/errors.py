"""Errors raised by :mod:`robostar_retarget` (one base class, named subclasses)."""

from __future__ import annotations

from robostar_core.errors import UnknownJointError as UnknownJointError  # the one class


class RetargetError(Exception):
    """Base class of every error raised by the retargeting package."""


class RobotModelError(RetargetError, ValueError):
    """A robot MJCF cannot be used: file missing, or required joints/sites/bodies absent."""


class TargetShapeError(RetargetError, ValueError):
    """Human targets or motion frames do not have the expected shape."""


class UnknownSolverError(RetargetError, ValueError):
    """The QP solver named in the configuration is not installed for qpsolvers."""


class ConfigError(RetargetError, ValueError):
    """A retargeting configuration value is out of range."""
