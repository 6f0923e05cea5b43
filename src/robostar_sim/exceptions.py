"""Errors of robostar_sim: one base class, named subclasses whose messages name the bad value."""

from __future__ import annotations

from robostar_core.errors import UnknownJointError

__all__ = [
    "BridgeError",
    "ConfigError",
    "InvalidReferenceError",
    "MissingTorqueLimitError",
    "RobostarSimError",
    "ShapeMismatchError",
    "UnknownFrameError",
    "UnknownJointError",
]


class RobostarSimError(Exception):
    """Base class of every error raised by robostar_sim."""


class UnknownFrameError(RobostarSimError, ValueError):
    """The model lacks a frame (site or body) that a metric needs."""


class ShapeMismatchError(RobostarSimError, ValueError):
    """An array does not have the shape its joint names imply."""


class InvalidReferenceError(RobostarSimError, ValueError):
    """A joint reference is not usable (NaN/inf values, non-increasing time stamps, ...)."""


class MissingTorqueLimitError(RobostarSimError, ValueError):
    """A joint has no torque limit (no actuatorfrcrange in the MJCF, no G1/Wuji default)."""


class ConfigError(RobostarSimError, ValueError):
    """An option is out of its valid range (the message names it and its value)."""


class BridgeError(RobostarSimError, RuntimeError):
    """The hardware bridge cannot do what was asked (bad mode, wrong message, not started...)."""
