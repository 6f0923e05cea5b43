"""ASL fingerspelling in the 133-D motion format: a word becomes a letter-by-letter motion.

One concept per module: ``alphabet`` (the letter handshapes, :func:`spelling`), ``speller``
(:class:`Fingerspeller`: a word -> right-arm and right-hand frames), ``splice`` (:func:`insert`,
:class:`StreamSplicer`) and ``reading`` (:func:`read_letters`). The alphabet holds one
right-hand pose per letter A-Z, fitted to the MediaPipe hand landmarks of the ASL
fingerspelling lexicon of sign.mt's ``spoken-to-signed`` package
(``robostar_data.synth.alphabet_fit`` fits and rewrites it).

:class:`Fingerspeller` spells at 4 letters per second beside the right shoulder, palm
forward, J and Z with their movement, doubled letters slid, digits by handshape or by name
(the sources and every parameter: :mod:`~robostar_core.motion.fingerspelling.speller` and
:mod:`~robostar_core.motion.fingerspelling.alphabet`).

:func:`insert` splices a word into a whole motion, :class:`StreamSplicer` into a motion that
arrives in chunks (the retarget node), both with :func:`~robostar_core.motion.transition.
transition` in and out at a quiet frame near the requested one. :func:`read_letters` reads a
motion back (hold detection + nearest letter), the check used by the tests and the benchmark.
"""

from robostar_core.motion.fingerspelling.alphabet import (
    DIGIT_HANDSHAPES,
    DIGIT_NAMES,
    LETTERS,
    MOVEMENT_LETTERS,
    SHIPPED_ALPHABET,
    FingerspellingAlphabet,
    default_alphabet,
    spellable,
    spelling,
)
from robostar_core.motion.fingerspelling.reading import (
    collapse_doubles,
    letter_accuracy,
    read_letters,
)
from robostar_core.motion.fingerspelling.speller import (
    FINGERSPELL_FLEXION,
    FINGERSPELL_LOCATION,
    FINGERSPELL_TWIST,
    LETTERS_PER_SECOND,
    Fingerspeller,
    FingerspellingTiming,
    SpelledWord,
)
from robostar_core.motion.fingerspelling.splice import StreamSplicer, insert

__all__ = [
    "DIGIT_HANDSHAPES",
    "DIGIT_NAMES",
    "FINGERSPELL_FLEXION",
    "FINGERSPELL_LOCATION",
    "FINGERSPELL_TWIST",
    "LETTERS",
    "LETTERS_PER_SECOND",
    "MOVEMENT_LETTERS",
    "SHIPPED_ALPHABET",
    "Fingerspeller",
    "FingerspellingAlphabet",
    "FingerspellingTiming",
    "SpelledWord",
    "StreamSplicer",
    "collapse_doubles",
    "default_alphabet",
    "insert",
    "letter_accuracy",
    "read_letters",
    "spellable",
    "spelling",
]
