"""Data: How2Sign (SOKE layout) and dictionary loaders, and the embedded SynthSign corpus."""

from robostar_generator.data.errors import (
    CorruptFileError,
    DataError,
    FingerspellingError,
    MissingAnnotationError,
    MissingFileError,
    UnknownSplitError,
    UnknownWordError,
)

__all__ = [
    "CorruptFileError",
    "DataError",
    "FingerspellingError",
    "MissingAnnotationError",
    "MissingFileError",
    "UnknownSplitError",
    "UnknownWordError",
]
