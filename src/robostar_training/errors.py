"""Errors raised by :mod:`robostar_training` (one base class, named subclasses)."""

from __future__ import annotations

__all__ = [
    "DistributedError",
    "ResumeError",
    "TrainError",
    "TrainingConfigError",
    "TrainingError",
    "TrainingInputError",
]


class TrainingError(Exception):
    """Base class of every error raised by a training loop or its shared pieces."""


class TrainingConfigError(TrainingError, ValueError):
    """An inconsistent training option; the message names the value."""


class TrainingInputError(TrainingError, ValueError):
    """Unusable training data (an empty split, a batch that does not fit the model)."""


class TrainError(TrainingError, RuntimeError):
    """The generator's training loop cannot go on (bad options or data, unreadable resume)."""


class ResumeError(TrainingError, RuntimeError):
    """A resume state that exists but cannot be read or does not fit the run."""


class DistributedError(TrainingError, RuntimeError):
    """An inconsistent torchrun environment (e.g. RANK without WORLD_SIZE)."""
