"""Word recall: subsequence DTW against a brute-force reference, and the metric on SynthSign
signs (rendered sentences find their words; a left-out word is missed)."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_baselines.lexicon import LexiconConcatenation
from robostar_core.motion.sign_search import SignSearchError, subsequence_dtw
from robostar_data.synth import SynthSign
from robostar_eval.exceptions import MismatchError
from robostar_eval.word_recall import WordRecall


def _brute_force(c: np.ndarray) -> float:
    """Textbook subsequence DTW: free start and end along the series (columns)."""
    n, m = c.shape
    D = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(m):
            if i == 0:
                best_prev = 0.0 if j == 0 else min(0.0, D[0, j - 1])
            else:
                cands = [D[i - 1, j]]
                if j > 0:
                    cands += [D[i - 1, j - 1], D[i, j - 1]]
                best_prev = min(cands)
            D[i, j] = c[i, j] + best_prev
    return float(D[-1].min())


@pytest.mark.parametrize("seed", range(6))
def test_subsequence_dtw_matches_the_textbook_recurrence(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lengths = rng.integers(1, 9, size=5)
    m = int(rng.integers(1, 15))
    costs = np.full((5, lengths.max(), m), np.inf)
    want = []
    for b, n in enumerate(lengths):
        c = rng.random((n, m)) * rng.choice([0.1, 1.0, 10.0])
        costs[b, :n] = c
        want.append(_brute_force(c))
    np.testing.assert_allclose(subsequence_dtw(costs, lengths)[0], want, rtol=1e-9, atol=1e-12)


def test_a_query_found_inside_a_longer_series_costs_nothing() -> None:
    rng = np.random.default_rng(0)
    series = rng.normal(size=(40, 2))
    query = series[12:20]
    c = np.linalg.norm(query[:, None] - series[None], axis=-1)
    cost, end = subsequence_dtw(c[None])
    assert cost[0] == pytest.approx(0.0, abs=1e-12) and end[0] == 19
    other = rng.normal(size=(8, 2)) + 5.0
    c2 = np.linalg.norm(other[:, None] - series[None], axis=-1)
    assert subsequence_dtw(c2[None])[0][0] > 1.0


def test_bad_cost_arrays_are_refused() -> None:
    with pytest.raises(SignSearchError):
        subsequence_dtw(np.zeros((3, 4)))
    with pytest.raises(SignSearchError):
        subsequence_dtw(np.zeros((2, 3, 4)), [1, 5])


@pytest.fixture(scope="module", params=["rotations", "joints"])
def corpus_and_recall(request) -> tuple[SynthSign, WordRecall, list[str]]:
    corpus = SynthSign(0, n_sentences=40, n_oov=0, instances_per_word=2)
    words = [w for w in corpus.lexicon if w in {"apple", "cat", "book", "school", "run",
             "happy", "mother", "water", "house", "dog", "car", "tree", "red", "eat",
             "teacher", "bread", "chair", "fish", "milk", "friend", "home", "sleep",
             "write", "blue", "big"}]  # fmt: skip
    lex = LexiconConcatenation(corpus.dictionary(words), fps=corpus.fps)
    return corpus, WordRecall.from_lexicon(lex, n_distractors=20, space=request.param), words


def test_rendered_sentences_sign_their_words_and_a_left_out_word_is_missed(
    corpus_and_recall,
) -> None:
    corpus, recall, words = corpus_and_recall
    rng = np.random.default_rng(1)
    texts, full, dropped, missing = [], [], [], []
    for k in range(6):
        gloss = [words[i] for i in rng.choice(len(words), size=4, replace=False)]
        texts.append(" ".join(gloss).capitalize() + ".")
        sentence_rng = np.random.default_rng(k)
        full.append(corpus.render_gloss(gloss, rng=sentence_rng))
        gone = int(rng.integers(0, 4))
        missing.append(gloss[gone].upper())
        dropped.append(corpus.render_gloss(gloss[:gone] + gloss[gone + 1 :], rng=sentence_rng))
    whole = recall.score(full, texts)
    assert whole.n_words == 24
    assert whole.recall >= 0.9  # another rendering than the dictionary's, same signs
    short = recall.score(dropped, texts)
    missed_keys = {(i, w) for i, w in short.missed}
    assert sum((i, w) in missed_keys for i, w in enumerate(missing)) >= 5
    assert short.recall <= whole.recall - 5 / 24 + 1e-9


def test_a_motion_of_other_words_scores_near_chance(corpus_and_recall) -> None:
    corpus, recall, words = corpus_and_recall
    texts = [" ".join(words[i : i + 4]) for i in range(0, 20, 4)]
    others = [
        corpus.render_gloss(words[(i + 10) % 25 : (i + 10) % 25 + 4]) for i in range(0, 20, 4)
    ]
    assert recall.score(others, texts).recall <= 0.4


def test_unknown_words_and_mismatched_inputs_are_named(corpus_and_recall) -> None:
    _, recall, _ = corpus_and_recall
    with pytest.raises(MismatchError):
        recall.score([np.zeros((10, 133), np.float32)], ["cat", "dog"])
    signs = {"A": np.zeros((5, 133)), "B": np.ones((5, 133))}
    strict = WordRecall(signs, lambda text: text.split())
    with pytest.raises(MismatchError, match="not in the sign dictionary"):
        strict.word_ranks(np.zeros((10, 133), np.float32), "A C")
    known_only = WordRecall(signs, lambda text: [w for w in text.split() if w in signs])
    empty = known_only.score([np.zeros((10, 133), np.float32)], ["nothing known"])
    assert empty.n_words == 0 and np.isnan(empty.recall)
