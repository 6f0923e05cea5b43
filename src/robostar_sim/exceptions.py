"""Errors of robostar_sim: one base class, named subclasses whose messages name the bad value."""

from __future__ import annotations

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


class UnknownJointError(RobostarSimError, KeyError):
    """A joint name is not part of the robot model."""

    def __init__(self, name: str, valid: list[str] | tuple[str, ...]) -> None:
        preview = ", ".join(list(valid)[:8]) + (", ..." if len(valid) > 8 else "")
        super().__init__(f"unknown joint {name!r}; the model has {len(valid)} joints: {preview}")
        self.name = name

    def __str__(self) -> str:  # KeyError would add quotes around the whole message
        return str(self.args[0])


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
