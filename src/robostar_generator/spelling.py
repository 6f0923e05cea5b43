"""Which words of a sentence are fingerspelled, and when: the generator's fingerspelling plan.

A word is fingerspelled when the sign dictionary does not know it (exact form, then the lemma
fallback of :mod:`robostar_generator.model.retrieval`), whatever its case (names and
lower-case words alike) and numbers included, unless it is an English function word that has
no sign of its own (:data:`FUNCTION_WORDS`: it is
dropped, as the lexicon baseline drops it too).

The learned generator signs the sentence *without* the spelled words (it never saw most of
them, and a name's few word pieces only blur its prompt; when no known word is left it runs
on the whole sentence for one finest token only, so it signs nothing of its own), and each
spelled word is spliced into the decoded motion at its predicted time: after the share of the
sentence's signed words that precede it, mapped onto the motion between its rest margins
(:func:`spell_frames`). The retarget stage does the splice
(:class:`robostar_core.motion.fingerspelling.StreamSplicer`), so the tokens stay the model's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robostar_core.interfaces import MAX_SPELLED_WORDS, spelled_word_fits
from robostar_core.motion.fingerspelling import Fingerspeller, SpelledWord, insert, spellable
from robostar_core.text import normalize_word

__all__ = ["FUNCTION_WORDS", "SpellingPlan", "plan_spelling", "spell_frames", "splice_plan"]

FUNCTION_WORDS = frozenset(
    {
        "A", "AN", "THE", "IS", "ARE", "AM", "WAS", "WERE", "BE", "BEEN", "BEING",
        "DO", "DOES", "DID", "WILL", "WOULD", "SHALL", "SHOULD", "CAN", "COULD", "MAY",
        "TO", "AT", "ON", "IN", "OF", "FOR", "BY", "WITH", "FROM", "INTO", "ONTO",
        "AND", "OR", "BUT", "THAT", "THIS", "IT", "ITS",
    }
)  # fmt: skip
"""Upper-case English function words that are dropped when the dictionary has no sign."""

REST_MARGIN_S = 0.3
"""Rest the generated motion holds at its start and end [s] (SynthSign's renders: 7 frames)."""


@dataclass(frozen=True)
class SpellingPlan:
    """A sentence split into what the model signs and what is fingerspelled.

    Attributes:
        text: the sentence without the spelled words (what the model reads); empty when
            nothing is left to sign (the model then runs for one finest token only).
        words: ``(word, share)``: each spelled word (as written, punctuation stripped) and the
            share of the signed words that precede it, in [0, 1].
    """

    text: str
    words: tuple[tuple[str, float], ...]

    def model_input(self, sentence: str, length: int | None = None) -> tuple[str, int | None]:
        """What the model generates from: ``(text, finest length)`` for the ``sentence`` this
        plan was made of (``length``: the caller's, ``None`` = predicted). Nothing left to
        sign: the whole sentence (the model needs a text) for one finest token only."""
        if self.words and not self.text:
            return sentence, 1
        return self.text or sentence, length


def plan_spelling(
    text: str,
    known: Callable[[str], bool],
    *,
    function_words: frozenset[str] = FUNCTION_WORDS,
    max_words: int = MAX_SPELLED_WORDS,
) -> SpellingPlan:
    """The fingerspelling plan of ``text``; ``known(word)`` says if the dictionary signs it.

    Unknown words past the first ``max_words``, and words that spell more than
    :data:`robostar_core.interfaces.MAX_SPELLED_LETTERS` letters (not words: a URL, a run of
    noise, a long number), are dropped: neither signed nor spelled. Tokens with no letter or
    digit (punctuation, another script) stay in the model's text but count as nothing to sign.
    """
    kept: list[str] = []
    spelled: list[tuple[str, int]] = []  # (word, signed words before it)
    signed = 0
    for word in str(text).split():
        w = normalize_word(word)
        if not w or known(word) or w in function_words:
            kept.append(word)
            signed += 1 if w and w not in function_words else 0
            continue
        written = word.strip(".,;:!?\"'()[]{}")
        if not spellable(written):  # e.g. a symbol that normalises to letters of no alphabet
            kept.append(word)
            continue
        if len(spelled) < max_words and spelled_word_fits(written):
            spelled.append((written, signed))
    if not spelled:
        return SpellingPlan(str(text), ())
    total = max(signed, 1)
    model_text = " ".join(kept) if signed else ""  # "": nothing left to sign
    return SpellingPlan(model_text, tuple((w, min(1.0, k / total)) for w, k in spelled))


def spell_frames(
    plan: SpellingPlan, n_frames: int, *, fps: float, margin_s: float = REST_MARGIN_S
) -> tuple[tuple[str, int], ...]:
    """``(word, frame)`` of each spelled word in a generated motion of ``n_frames`` frames."""
    margin = min(round(margin_s * fps), n_frames // 4)
    span = max(0, n_frames - 2 * margin)
    return tuple((w, round(margin + share * span)) for w, share in plan.words)


def splice_plan(
    data: np.ndarray, plan: SpellingPlan, *, fps: float, speller: Fingerspeller | None = None
) -> tuple[np.ndarray, list[tuple[SpelledWord, int]]]:
    """The generated (T, 133) motion with the plan's words fingerspelled in (offline, whole
    motion; the retarget stage does the same while streaming). Returns the motion and, per
    word, its :class:`~robostar_core.motion.fingerspelling.SpelledWord` and first frame."""
    return insert(data, spell_frames(plan, len(data), fps=fps), fps=fps, speller=speller)
