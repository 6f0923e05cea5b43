"""Errors of the generator package: one base class, named subclasses that name the bad value."""

from __future__ import annotations

from robostar_generator.errors import CheckpointError as CheckpointError  # the one class
from robostar_generator.errors import RobostarGeneratorError


class GeneratorError(RobostarGeneratorError):
    """Base class of every error raised by :mod:`robostar_generator.model`."""


class GeneratorConfigError(GeneratorError, ValueError):
    """An inconsistent :class:`~robostar_generator.model.config.GeneratorConfig` value."""


class EmptyTextError(GeneratorError, ValueError):
    """The input text is empty or whitespace only."""


class TokenRangeError(GeneratorError, ValueError):
    """A motion token id outside its part vocabulary, or a bad token tensor shape."""


class LengthRangeError(GeneratorError, ValueError):
    """A requested or target finest-scale length outside ``[1, max_tokens]``."""


class BackboneError(GeneratorError, ValueError):
    """An unknown backbone kind, a missing checkpoint directory or an unsupported family."""
