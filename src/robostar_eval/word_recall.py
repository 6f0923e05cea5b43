"""Word recall: is every dictionary word of the sentence signed somewhere in the motion?

DTW-JPE and the text-dependence columns score a motion as a whole; a motion can be close to
its reference and still leave a word out. Word recall asks, for each word of the sentence that
the sign dictionary knows, whether its sign occurs in the generated motion:

1. the word's **query** is its dictionary sign: the lexicon baseline's clip (the medoid of its
   instances, rest trimmed; :class:`~robostar_baselines.lexicon.LexiconConcatenation`);
2. query and motion become per-frame features of body, left and right hand: by default the
   format's own joint rotations (axis-angle of the 10 upper-body joints and 15 per hand [rad],
   independent of the signer's proportions); ``space="joints"``: forward-kinematics points
   (12 body points at the root, 21 keypoints per hand at its wrist [m]). The frame cost
   ``c(i, j)`` is the mean distance over the body's points plus that over each hand's;
3. the query is searched in the motion by **subsequence DTW** (the query is matched whole, the
   motion's matched span starts and ends anywhere; steps (1, 0), (0, 1), (1, 1)); its cost is
   the accumulated cost divided by the query's length [m per query frame]. Features, cost and
   search are :mod:`robostar_core.motion.sign_search`'s;
4. the same search is run for ``n_distractors`` (20) other dictionary signs, drawn at random
   (seeded per sentence and word) among the words that are not in the sentence; the word
   counts as **signed** when at most ``tolerance`` (1) of them match better than its own sign.

Recall is signed words / dictionary words, over the split; a word repeated in a sentence
counts once. The ground truth's own score is the metric's ceiling on that data (a corpus
grammar may modify signs: SynthSign's test split scores about 0.96), so reports print it
beside every model. Chance level is about (tolerance + 1) / (n_distractors + 1) = 0.1.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from robostar_core.motion.fk import BuiltinSkeleton, Skeleton
from robostar_core.motion.sign_search import search, sign_features
from robostar_eval.exceptions import InvalidInputError, MismatchError

__all__ = ["WordRecall", "WordRecallScores"]


@dataclass(frozen=True)
class WordRecallScores:
    """Word recall of a set of motions.

    Attributes:
        recall: signed words / dictionary words (NaN when no sentence has one).
        n_words: dictionary words scored.
        per_sentence: (signed, total) per sentence.
        missed: (sentence index, dictionary key) of every word not found.
        ranks: distractors that matched better than the word's own sign, per scored word.
    """

    recall: float
    n_words: int
    per_sentence: list[tuple[int, int]] = field(default_factory=list)
    missed: list[tuple[int, str]] = field(default_factory=list)
    ranks: list[int] = field(default_factory=list)

    space: str = "rotations"

    def summary(self) -> dict[str, float]:
        """``{"word_recall": ...}`` (the Table 1 key; ``word_recall_joints`` in that space)."""
        key = "word_recall" if self.space == "rotations" else f"word_recall_{self.space}"
        return {key: self.recall}


class WordRecall:
    """Scores word recall against a sign dictionary (see the module docstring).

    Args:
        signs: dictionary key -> the query sign, (T, 133) at the motions' frame rate.
        words_of: sentence -> the dictionary keys of its words (e.g. the lexicon baseline's
            ``plan(text).signed``); keys not in ``signs`` are an error.
        n_distractors: other signs each word is compared with.
        tolerance: distractors allowed to match better than the word's own sign.
        seed: seed of the distractor draw (per sentence index and word).
        space: feature space, ``"rotations"`` or ``"joints"``
            (:func:`robostar_core.motion.sign_search.sign_features`).
        skeleton: FK backend of ``"joints"`` (default :class:`BuiltinSkeleton`).
    """

    def __init__(
        self,
        signs: Mapping[str, np.ndarray],
        words_of: Callable[[str], Sequence[str]],
        *,
        n_distractors: int = 20,
        tolerance: int = 1,
        seed: int = 0,
        space: str = "rotations",
        skeleton: Skeleton | None = None,
    ) -> None:
        if len(signs) < 2:
            raise InvalidInputError("word recall needs a dictionary of at least 2 signs")
        if n_distractors < 1 or tolerance < 0:
            raise InvalidInputError(
                f"need n_distractors >= 1 and tolerance >= 0, got {n_distractors}, {tolerance}"
            )
        self.keys = sorted(signs)
        self.words_of = words_of
        self.n_distractors = int(n_distractors)
        self.tolerance = int(tolerance)
        self.seed = int(seed)
        self.skeleton = skeleton or BuiltinSkeleton()
        self.space = space
        self._features = {k: self._of(signs[k]) for k in self.keys}

    def _of(self, data: np.ndarray):
        return sign_features(data, self.skeleton, space=self.space)

    @classmethod
    def from_lexicon(cls, lexicon, **kwargs) -> WordRecall:
        """Queries and word lookup of a lexicon baseline (``signs`` and ``plan``)."""
        return cls(lexicon.signs, lambda text: lexicon.plan(text).signed, **kwargs)

    def sentence_words(self, text: str) -> list[str]:
        """The distinct dictionary keys of ``text``, in order of first occurrence."""
        keys = list(dict.fromkeys(self.words_of(text)))
        unknown = [k for k in keys if k not in self._features]
        if unknown:
            raise MismatchError(f"words {unknown} of {text!r} are not in the sign dictionary")
        return keys

    def _distractors(self, index: int, position: int, exclude: set[str]) -> list[str]:
        pool = [k for k in self.keys if k not in exclude]
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, index, position]))
        n = min(self.n_distractors, len(pool))
        return [pool[i] for i in rng.choice(len(pool), size=n, replace=False)]

    def word_ranks(self, motion: np.ndarray, text: str, index: int = 0) -> dict[str, int]:
        """For each dictionary word of ``text``: how many distractors match ``motion`` better
        than its own sign (0 = its own sign is the best match)."""
        words = self.sentence_words(text)
        if not words:
            return {}
        series = self._of(motion)
        queries: list[str] = []
        for p, w in enumerate(words):
            queries += [w, *self._distractors(index, p, set(words))]
        per_frame, _ = search([self._features[q] for q in queries], series)
        out: dict[str, int] = {}
        start = 0
        for w in words:
            stop = start + 1 + min(self.n_distractors, len(self.keys) - len(words))
            own, others = per_frame[start], per_frame[start + 1 : stop]
            out[w] = int(np.sum(others < own))
            start = stop
        return out

    def score(self, motions: Sequence[np.ndarray], texts: Sequence[str]) -> WordRecallScores:
        """Word recall of ``motions`` (T_i, 133), each the rendering of ``texts[i]``."""
        if len(motions) != len(texts):
            raise MismatchError(f"{len(motions)} motions for {len(texts)} sentences")
        per_sentence, missed, ranks = [], [], []
        for i, (m, t) in enumerate(zip(motions, texts, strict=True)):
            r = self.word_ranks(m, t, i)
            signed = [w for w, k in r.items() if k <= self.tolerance]
            per_sentence.append((len(signed), len(r)))
            missed += [(i, w) for w, k in r.items() if k > self.tolerance]
            ranks += list(r.values())
        n = sum(t for _, t in per_sentence)
        recall = sum(s for s, _ in per_sentence) / n if n else float("nan")
        return WordRecallScores(float(recall), n, per_sentence, missed, ranks, self.space)
