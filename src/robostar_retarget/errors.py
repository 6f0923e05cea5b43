"""Errors raised by :mod:`robostar_retarget` (one base class, named subclasses)."""

from __future__ import annotations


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


class UnknownJointError(RetargetError, KeyError):
    """A joint name is not part of the robot spec or trajectory."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0]) if self.args else ""
