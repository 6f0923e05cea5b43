"""Motion data: sources (``datasets.py``), How2Sign (SOKE layout), the sign dictionary,
fingerprints and the embedded SynthSign corpus (``synth/``)."""

from robostar_data.errors import (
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
