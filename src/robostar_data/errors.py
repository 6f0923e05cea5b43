"""Errors raised by :mod:`robostar_data` (one base class, named subclasses)."""

from __future__ import annotations

from robostar_core.motion.errors import FingerspellingError as CoreFingerspellingError


class DataError(Exception):
    """Base class of every error raised by the data package."""


class CorruptFileError(DataError, ValueError):
    """A data file cannot be read or holds invalid content; the message names the file."""


class MissingFileError(DataError, FileNotFoundError):
    """A required file or folder does not exist; the message names the path."""


class MissingAnnotationError(DataError, KeyError):
    """A clip has no annotation row (or an annotation row has no clip); names both."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class UnknownSplitError(DataError, ValueError):
    """A split name is not one of the valid names (the message lists them)."""


class UnknownWordError(DataError, KeyError):
    """A word is neither in the lexicon nor spellable with the fingerspelling alphabet."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class CorpusConfigError(DataError, ValueError):
    """A SynthSign option is out of range (the message names it and its value)."""


class UnknownSourceError(DataError, ValueError):
    """A motion source name (``--data``) or split that does not exist; names the choices."""


class FingerspellingError(DataError, CoreFingerspellingError):
    """The fingerspelling lexicon cannot be found, read or fitted (a subclass of the motion
    format's :class:`~robostar_core.motion.errors.FingerspellingError`, so one ``except``
    catches both)."""
