"""Errors of the tokenizer package: one base class, named subclasses naming the bad value."""

from __future__ import annotations

from robostar_generator.errors import CheckpointError, RobostarGeneratorError

__all__ = [
    "CheckpointError",
    "EmptyBatchError",
    "LevelsError",
    "NonFiniteInputError",
    "OffGridCodeError",
    "ShapeError",
    "TokenIndexError",
    "TokenizerError",
]


class TokenizerError(RobostarGeneratorError):
    """Base class of every error raised by ``robostar_generator.tokenizer``."""


class LevelsError(TokenizerError, ValueError):
    """FSQ levels are not a non-empty tuple of integers >= 2."""


class ShapeError(TokenizerError, ValueError):
    """A tensor has the wrong rank or last dimension, or lengths disagree with the data."""


class NonFiniteInputError(TokenizerError, ValueError):
    """Motion or latent input contains NaN or infinity at a valid (unpadded) position."""


class EmptyBatchError(TokenizerError, ValueError):
    """A batch has no valid frame at all (all lengths zero), or a sequence has length 0."""


class TokenIndexError(TokenizerError, IndexError):
    """A token id lies outside the part vocabulary [0, K_p)."""


class OffGridCodeError(TokenizerError, ValueError):
    """A code vector passed to ``codes_to_indices`` is not on the FSQ grid."""
