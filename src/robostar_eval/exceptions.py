"""Errors raised by the evaluation suite (one base class, named subclasses)."""

from __future__ import annotations


class EvalError(Exception):
    """Base class of every error raised by :mod:`robostar_eval`."""


class InvalidInputError(EvalError, ValueError):
    """An array has the wrong shape, is empty or holds NaN/inf values."""


class SequenceTooShortError(InvalidInputError):
    """A sequence has too few frames for the metric (dynamics need at least 2 frames)."""


class MismatchError(EvalError, ValueError):
    """Predictions and references do not pair up (different counts or names)."""


class CheckpointError(EvalError, RuntimeError):
    """A back-translator checkpoint or a prediction folder cannot be read."""
