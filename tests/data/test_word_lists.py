"""Word lists (generator training data outside the grammar) and the out-of-grammar
evaluation set: what they contain, what they exclude, and that the shipped set cannot drift."""

from __future__ import annotations

import collections

import numpy as np
import pytest

from robostar_baselines.lexicon import LexiconConcatenation
from robostar_data.synth import SynthSign
from robostar_data.synth.word_lists import (
    signable_words,
    word_list_motions,
    word_lists,
    word_lists_fingerprint,
)
from robostar_eval.out_of_grammar import CATEGORIES, draw_set, load_set


@pytest.fixture(scope="module")
def corpus() -> SynthSign:
    return SynthSign(0)


def test_word_lists_are_distinct_signable_and_leave_out_what_they_must(corpus) -> None:
    words = set(signable_words(corpus))
    assert not words & set(corpus.oov_words)  # held-out words never trained on
    assert not {"fall", "fall_season"} & words  # one written form, two entries: ambiguous
    first = word_lists(corpus, 300, seed=3)
    excluded = {first[0].text, first[1].text}
    lists = word_lists(corpus, 300, seed=3, exclude=excluded)
    texts = [w.text for w in lists]
    assert len(set(texts)) == 300 and not excluded & set(texts)
    assert all(set(w.gloss) <= words and 2 <= len(w.gloss) <= 9 for w in lists)
    assert any(len(set(w.gloss)) < len(w.gloss) for w in lists)  # some repeat a word
    grammar = {s.text for sp in ("train", "val", "test") for s in corpus.sentence_objects(sp)}
    assert not grammar & set(texts)
    assert [w.text for w in word_lists(corpus, 300, seed=3)] == [w.text for w in first]


def test_a_word_list_is_rendered_word_by_word_and_the_lexicon_reads_it_back(corpus) -> None:
    motions = word_list_motions(corpus, 12, seed=5)
    lists = word_lists(corpus, 12, seed=5)
    lex = LexiconConcatenation(corpus.dictionary(sorted({g for w in lists for g in w.gloss})))
    for m, w in zip(motions, lists, strict=True):
        assert m.text == w.text and m.data.shape[1] == 133 and np.all(np.isfinite(m.data))
        keys = [lex.lookup(g) for g in w.gloss]
        assert lex.plan(m.text).signed == keys  # every word signed, in the written order
    again = word_list_motions(corpus, 12, seed=5)
    assert word_lists_fingerprint(motions, corpus) == word_lists_fingerprint(again, corpus)
    other = word_list_motions(corpus, 12, seed=6)
    assert word_lists_fingerprint(other, corpus) != word_lists_fingerprint(motions, corpus)


def test_the_shipped_out_of_grammar_set_is_what_the_code_draws(corpus) -> None:
    shipped = load_set()
    assert draw_set(corpus) == shipped, "the set changed: ship it as a new version"
    counts = collections.Counter(s["category"] for s in shipped["sentences"])
    assert counts == {c: n for c, (n, _, _) in CATEGORIES.items()}
    assert shipped["corpus_fingerprint"] == corpus.fingerprint()


def test_out_of_grammar_sentences_are_outside_the_grammar_and_mostly_signable(corpus) -> None:
    shipped = load_set()["sentences"]
    grammar = {s.text.lower() for sp in ("train", "val", "test", "oov")
               for s in corpus.sentence_objects(sp)}  # fmt: skip
    assert not grammar & {s["text"].lower() for s in shipped}
    lex = LexiconConcatenation(corpus.dictionary(sorted(signable_words(corpus))))
    for s in shipped:
        plan = lex.plan(s["text"])
        spelled = [w for w, a in plan.items if a == "spell"]
        assert len(plan.signed) >= 2
        assert (len(spelled) == 1) == (s["category"] == "with_name"), s
        if s["category"] == "repeated":
            assert len(set(plan.signed)) < len(plan.signed)
    orders = {tuple(s["gloss"]) for s in shipped if s["category"] == "english_order"}
    test_glosses = {tuple(s.gloss) for s in corpus.sentence_objects("test")}
    assert orders and not orders & test_glosses  # the test sentences' signs, reordered
