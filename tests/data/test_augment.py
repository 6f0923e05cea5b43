"""Augmentation sentences from other SynthSign seeds never include seed 0's held-out ones."""

from __future__ import annotations

import pytest

from robostar_data.synth import SynthSign, gloss_string
from robostar_data.synth.augment import augmentation_motions, held_out_keys


@pytest.mark.slow
def test_other_seeds_add_sentences_but_none_held_out() -> None:
    base = SynthSign(0, n_sentences=300, n_oov=20)
    texts, glosses, words = held_out_keys(base)
    assert texts and glosses and words
    motions, used = augmentation_motions(base, [0, 1], splits=("train",))
    assert list(used) == ["synthsign1"]  # the base seed itself is skipped
    assert motions and all(m.name.startswith("synth1_") for m in motions)
    other = {s.text: s for s in SynthSign(1).sentence_objects("train")}
    for m in motions:
        s = other[m.text]
        assert m.text.lower() not in texts and gloss_string(s.gloss) not in glosses
        assert not (set(s.gloss) & words)
    # the same sign language: a word is signed alike in both corpora
    assert SynthSign(1).signs == base.signs
