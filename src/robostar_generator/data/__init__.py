"""Data: How2Sign (SOKE layout) and dictionary loaders, and the embedded SynthSign corpus."""

from robostar_generator.data.errors import (
    CorpusConfigError,
    CorruptFileError,
    DataError,
    FingerspellingError,
    MissingAnnotationError,
    MissingFileError,
    UnknownSplitError,
    UnknownWordError,
)

__all__ = [
    "CorpusConfigError",
    "CorruptFileError",
    "DataError",
    "FingerspellingError",
    "MissingAnnotationError",
    "MissingFileError",
    "UnknownSplitError",
    "UnknownWordError",
]
