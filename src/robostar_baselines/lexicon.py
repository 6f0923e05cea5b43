"""Lexicon concatenation: the zero-training baseline every text-to-sign model must beat.

What sign.mt's spoken-to-signed pipeline does, on the 133-D motion format:

1. the sentence is split into words; each becomes its upper-case alphanumeric form and is
   looked up in the sign dictionary, exact form first, then the suffix lemmas of the
   retrieval module (``LIKES -> LIKE``, ``CHILDREN`` stays unmatched);
2. a matched word contributes its dictionary sign's *best instance* (the medoid of its
   instances: the one with the lowest mean distance to the others after resampling to a
   common length), with the rest pose trimmed (below);
3. a word the dictionary lacks (names included, whatever their case, and numbers) is
   fingerspelled letter by letter (``spell``; by default the ASL fingerspeller of
   :mod:`robostar_core.motion.fingerspelling`: real letter handshapes, 4 letters/s, J and Z
   with their movement), unless it is an English function word (:data:`FUNCTION_WORDS`:
   articles, copulas, auxiliaries, common prepositions), which has no sign of its own;
   ``fingerspell=False`` drops unknown words instead;
4. the signs are concatenated in sentence order with minimum-jerk transitions whose length
   grows with the distance the wrists travel, starting and ending at the rest pose.

It uses the dictionary (and an alphabet for fingerspelling), never a corpus grammar or a
gloss: English word order, no non-manual markers, one signer's instance per word.

Rest trimming (:func:`robostar_core.motion.transition.trim_rest`): a dictionary clip starts
and ends at rest, and only its active part is concatenated. A fingerspelled clip is trimmed at
:data:`SPELLED_ACTIVE_FRACTION`: its letters all sit at the fingerspelling place, far from rest,
while a sign's threshold (0.95) would cut the letters less far from rest than the farthest.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from robostar_baselines.errors import BaselineInputError
from robostar_core.motion import Motion, layout
from robostar_core.motion.errors import FingerspellingError
from robostar_core.motion.fingerspelling import (
    DIGIT_HANDSHAPES,
    Fingerspeller,
    spellable,
    spelling,
)
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_core.motion.layout import MANUAL
from robostar_core.motion.transition import min_jerk, transition, trim_rest
from robostar_core.text import normalize_word
from robostar_generator.model.retrieval import lemma_candidates
from robostar_generator.spelling import FUNCTION_WORDS

__all__ = [
    "FUNCTION_WORDS",
    "LexiconConcatenation",
    "LexiconPlan",
    "min_jerk",
    "synthsign_renderer_lookup",
]


SPELLED_ACTIVE_FRACTION = 0.5
"""Rest-trimming threshold of fingerspelled clips (keeps every letter, cuts the rest)."""


def _resample_linear(x: np.ndarray, n: int) -> np.ndarray:
    t = np.linspace(0, len(x) - 1, n)
    i0 = np.floor(t).astype(int)
    i1 = np.minimum(i0 + 1, len(x) - 1)
    a = (t - i0)[:, None]
    return (1 - a) * x[i0] + a * x[i1]


def medoid(instances: Sequence[np.ndarray], *, n: int = 32) -> int:
    """Index of the instance with the lowest mean distance to the others (linear resampling
    of the manual dimensions to ``n`` frames; the first instance on a tie or when alone)."""
    if len(instances) <= 2:
        return 0
    flat = np.stack([_resample_linear(np.asarray(x)[:, MANUAL], n).ravel() for x in instances])
    d = np.linalg.norm(flat[:, None] - flat[None], axis=-1)
    return int(np.argmin(d.sum(axis=1)))


@dataclass(frozen=True)
class LexiconPlan:
    """What the baseline does with one sentence: each word and how it is performed.

    ``items``: (word as written, action) with action ``"sign:<KEY>"``, ``"spell"`` or
    ``"drop"``.
    """

    items: list[tuple[str, str]] = field(default_factory=list)

    @property
    def signed(self) -> list[str]:
        """Dictionary keys signed, in order."""
        return [a[5:] for _, a in self.items if a.startswith("sign:")]


class LexiconConcatenation:
    """Zero-training lexicon concatenation (see the module docstring).

    Args:
        dictionary: word -> instances (``Motion`` or (T, 133) arrays at ``fps``); keys are
            matched by their upper-case alphanumeric form (``Motion.text`` when given, so a
            SynthSign entry ``fall_season`` with text ``fall`` is found as ``FALL``).
        spell: word -> (T, 133) fingerspelled clip (starting and ending at rest, like a
            dictionary clip); ``None``: the ASL :class:`~robostar_core.motion.fingerspelling.
            Fingerspeller` from the rest pose.
        fingerspell: ``False`` drops unknown words instead of spelling them.
        fps: frame rate of the clips and the output [frames/s].
        active_fraction: rest-trimming threshold (:func:`trim_rest`); 0.95 was the best of
            0.1-0.95 on SynthSign's validation split (DTW-JPE body 6.13 -> 4.79, hand 6.51 ->
            4.38 over 40 sentences).
        rest_frames: frames held at rest before the first and after the last sign.
        function_words: words dropped when the dictionary lacks them.
    """

    def __init__(
        self,
        dictionary: Mapping[str, Sequence[Motion | np.ndarray]],
        *,
        spell: Callable[[str], np.ndarray] | None = None,
        fingerspell: bool = True,
        fps: float = layout.DEFAULT_FPS,
        active_fraction: float = 0.95,
        rest_frames: int = 7,
        function_words: frozenset[str] = FUNCTION_WORDS,
    ) -> None:
        if not dictionary:
            raise BaselineInputError("the lexicon baseline needs a non-empty dictionary")
        self.fps = float(fps)
        self.fingerspell = bool(fingerspell)
        self._speller: Fingerspeller | None = None
        self.spell = (spell or self._asl_spell) if self.fingerspell else None
        self.active_fraction = float(active_fraction)
        self.rest_frames = int(rest_frames)
        self.function_words = function_words
        self._skeleton = BuiltinSkeleton()
        self.signs: dict[str, np.ndarray] = {}
        rest = []
        for word, instances in dictionary.items():
            arrays = [np.asarray(getattr(x, "data", x), dtype=np.float32) for x in instances]
            if not arrays:
                continue
            text = getattr(instances[0], "text", "") or word
            key = normalize_word(text) or normalize_word(word)
            if not key or key in self.signs:
                continue
            best = arrays[medoid(arrays)]
            self.signs[key] = trim_rest(best, active_fraction=self.active_fraction)
            rest.append(best[0])
        self.rest = np.mean(rest, axis=0).astype(np.float32)  # (133,) mean rest pose

    def _asl_spell(self, word: str) -> np.ndarray:
        """The word fingerspelled from the rest pose and back (the default ``spell``)."""
        if self._speller is None:
            self._speller = Fingerspeller()
        data = self._speller.spell(word, fps=self.fps, base_from=self.rest).data
        return np.concatenate([self.rest[None], data, self.rest[None]])

    # --- planning ---------------------------------------------------------------------------
    def lookup(self, word: str) -> str | None:
        """Dictionary key of one written word (exact form, then lemma fallback) or ``None``."""
        w = normalize_word(word)
        if not w:
            return None
        if w in self.signs:
            return w
        return next((c for c in lemma_candidates(w) if c in self.signs), None)

    def plan(self, text: str) -> LexiconPlan:
        """The per-word actions for ``text`` (sentence order)."""
        items = []
        for word in text.split():
            w = normalize_word(word)
            if not w:
                continue
            key = self.lookup(word)
            if key is not None:
                items.append((word, f"sign:{key}"))
            elif w in self.function_words or self.spell is None or not spellable(w):
                items.append((word, "drop"))
            else:
                items.append((word, "spell"))
        return LexiconPlan(items)

    # --- rendering --------------------------------------------------------------------------
    def transition(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Minimum-jerk in-between frames from pose ``a`` to pose ``b`` (133,), exclusive
        (:func:`robostar_core.motion.transition.transition`)."""
        return transition(a, b, fps=self.fps, skeleton=self._skeleton)

    def clips(self, text: str) -> list[np.ndarray]:
        """The trimmed clip of every signed or spelled word, in order."""
        out = []
        for word, action in self.plan(text).items:
            if action.startswith("sign:"):
                out.append(self.signs[action[5:]])
            elif action == "spell" and self.spell is not None:
                spelled = np.asarray(self.spell(normalize_word(word)), dtype=np.float32)
                out.append(trim_rest(spelled, active_fraction=SPELLED_ACTIVE_FRACTION))
        return out

    def generate(self, text: str) -> Motion:
        """(T, 133) motion of ``text``; a sentence with nothing to sign holds the rest pose."""
        rest = np.repeat(self.rest[None], self.rest_frames, axis=0)
        parts = [rest]
        prev = self.rest
        for clip in self.clips(text):
            parts += [self.transition(prev, clip[0]), clip]
            prev = clip[-1]
        if len(parts) > 1:
            parts.append(self.transition(prev, self.rest))
        parts.append(rest)
        return Motion(np.concatenate(parts).astype(np.float32), fps=self.fps, text=text)

    @classmethod
    def from_synthsign(cls, corpus, **kwargs) -> LexiconConcatenation:
        """The baseline on a SynthSign corpus: its dictionary, fingerspelling by its renderer
        (canonical signer) for words it lacks."""

        def spell(word: str) -> np.ndarray:
            try:  # digits as their letter handshape or spelled name, as the fingerspeller does
                letters = "".join(DIGIT_HANDSHAPES.get(c, c) for c in spelling(word)).lower()
            except FingerspellingError:
                letters = ""
            if not letters:
                raise BaselineInputError(f"cannot fingerspell {word!r}")
            return corpus.render_gloss([f"fs-{letters}"])

        return cls(corpus.dictionary(), spell=spell, fps=corpus.fps, **kwargs)


def synthsign_renderer_lookup(corpus) -> Callable[[str], Motion]:
    """A stronger, SynthSign-only reference: the baseline's word -> sign lookup in English order,
    but rendered by the corpus' own renderer (canonical signer, task-space transitions) instead
    of concatenating dictionary clips. It still ignores the grammar (order, dropped words,
    non-manual markers); only the corpus can render like this, real dictionaries cannot."""
    from robostar_data.synth import lexicon as lx

    lex = LexiconConcatenation(corpus.dictionary(), fps=corpus.fps)
    entry: dict[str, str] = {}
    for word in corpus.lexicon:
        entry.setdefault(normalize_word(lx.surface(word)), word)

    def generate(text: str) -> Motion:
        gloss = [entry[k] for k in lex.plan(text).signed]
        return Motion(corpus.render_gloss(gloss), fps=corpus.fps, text=text)

    return generate
