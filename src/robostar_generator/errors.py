"""The generator package's error base, and the errors its sub-packages share.

Every error raised by :mod:`robostar_generator` derives from :class:`RobostarGeneratorError`:
the model's (:class:`~robostar_generator.model.exceptions.GeneratorError` and its
subclasses), the tokenizer's (:class:`~robostar_generator.tokenizer.exceptions.TokenizerError`
and its subclasses) and :class:`CheckpointError`, one class for every checkpoint this package
reads (generator directories, tokenizer files, token files).
"""

from __future__ import annotations

__all__ = ["CheckpointError", "RobostarGeneratorError"]


class RobostarGeneratorError(Exception):
    """Base class of every error raised by ``robostar_generator``."""


class CheckpointError(RobostarGeneratorError, OSError):
    """A checkpoint that is missing, unreadable, of another format or that does not match
    the code; the message names the file."""
