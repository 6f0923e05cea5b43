"""SynthSign: the embedded, procedurally generated sign corpus (numpy only).

Usage::

    corpus = SynthSign(seed=0)                  # or SynthSign.cached("outputs/cache", 0)
    corpus.split("train")                       # list[Motion], Motion.text = English
    corpus.sentences("test"), corpus.glosses("test")
    corpus.lexicon, corpus.signs["apple"]       # 539 entries and their phonology
    corpus.dictionary(["apple"])                # word -> isolated renderings
    corpus.render_gloss(["you", "like", "fs-anna"])  # (T, 133) for any gloss line

Modules: :mod:`lexicon` (words), :mod:`phonology` (handshapes, locations, movements,
orientations, non-manuals), :mod:`inventory` (word -> sign), :mod:`grammar` (sentences and
glosses), :mod:`render` (timelines, transitions, signer variation, IK), :mod:`fingerspelling`
(A-Z from real landmarks), :mod:`corpus` (splits, cache, statistics), :mod:`build_assets`.
"""

from robostar_data.synth.alphabet_fit import FingerspellingAlphabet, default_alphabet
from robostar_data.synth.corpus import SPLITS, SynthSign
from robostar_data.synth.grammar import Sentence, gloss_string
from robostar_data.synth.phonology import HANDSHAPES, Sign
from robostar_data.synth.render import Signer

__all__ = [
    "HANDSHAPES",
    "SPLITS",
    "FingerspellingAlphabet",
    "Sentence",
    "Sign",
    "Signer",
    "SynthSign",
    "default_alphabet",
    "gloss_string",
]
