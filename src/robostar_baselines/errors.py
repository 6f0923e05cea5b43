"""Errors raised by :mod:`robostar_baselines` (one base class, named subclasses)."""

from __future__ import annotations


class BaselineError(Exception):
    """Base class of every error raised by the baselines and the ablation study."""


class BaselineConfigError(BaselineError, ValueError):
    """An inconsistent baseline, variant or study option; the message names the value."""


class BaselineCheckpointError(BaselineError, OSError):
    """A checkpoint directory is missing, of another kind, or unreadable; names the path."""


class BaselineInputError(BaselineError, ValueError):
    """Bad input to a baseline (empty text, NaN motion, out-of-range ids or lengths)."""


class StoreError(BaselineError, ValueError):
    """The results store holds a malformed line; the message names the file and line."""
