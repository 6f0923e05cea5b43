"""The project's open-domain speech set: 26 validation + 26 held-out sentences, none from
SynthSign, each half with words the domain LM does not know."""

from __future__ import annotations

import pytest

from robostar_asr.eval_sets import open_domain_set
from robostar_asr.text import normalize


@pytest.mark.slow
def test_halves_are_disjoint_and_outside_the_corpus() -> None:
    from robostar_data.synth.lm_text import DEFAULT_AUGMENT_SEEDS, lm_sentences

    halves = {k: [normalize(s) for s in v] for k, v in open_domain_set().items()}
    assert len(halves["val"]) == len(halves["test"]) == 26
    assert not set(halves["val"]) & set(halves["test"])
    train, vocab = lm_sentences("train", augment_seeds=DEFAULT_AUGMENT_SEEDS)
    corpus = {normalize(s) for s in train}
    for split in ("val", "test", "oov"):
        corpus |= {normalize(s) for s in lm_sentences(split)[0]}
    assert not (set(halves["val"]) | set(halves["test"])) & corpus
    for sents in halves.values():  # open domain: every half has words the domain lacks
        assert {w for s in sents for w in s.split()} - set(vocab)
