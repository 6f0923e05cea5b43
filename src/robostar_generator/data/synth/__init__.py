"""SynthSign: the embedded, procedurally generated sign corpus (numpy only)."""

from robostar_generator.data.synth.corpus import SPLITS, SynthSign
from robostar_generator.data.synth.fingerspelling import FingerspellingAlphabet, default_alphabet
from robostar_generator.data.synth.grammar import Sentence, gloss_string
from robostar_generator.data.synth.phonology import HANDSHAPES, Sign
from robostar_generator.data.synth.render import Signer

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
