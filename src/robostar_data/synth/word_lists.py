"""Word lists: SynthSign renderings of sentences its grammar would never produce.

Users type English, not SynthSign's grammar: "Fish son bread chair cookie." A generator
trained only on the grammar's sentences learns which orders to expect and drops words when the
order is new. A **word list** is a sequence of 2-8 signable lexicon words in random order
(sometimes one repeated), its text their written forms ("Fish son bread chair cookie."), and
its motion the corpus renderer's rendering of exactly that gloss, word by word, by a random
signer, with no non-manual marker: what a signer asked to sign these words in this order
would do, and what the lexicon baseline's lookup renders.

:func:`word_list_motions` makes them for training (seeded; the base corpus' held-out words
and every sentence of a given exclusion set, e.g. the out-of-grammar evaluation set, left
out); :func:`word_lists_fingerprint` names them for a trained model's provenance.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from robostar_core.motion import Motion
from robostar_core.text import normalize_word
from robostar_data.fingerprint import frames_digest
from robostar_data.synth import lexicon as lx
from robostar_data.synth.corpus import SynthSign
from robostar_data.synth.render import Signer, solve_batched

__all__ = [
    "WordList",
    "signable_words",
    "word_list_motions",
    "word_list_text",
    "word_lists",
    "word_lists_fingerprint",
]

MIN_WORDS, MAX_WORDS = 2, 8
REPEAT_PROB = 0.1
_SEED_TAG = 0x3D11  # separates the word-list draw from every other use of the corpus seed


@dataclass(frozen=True)
class WordList:
    """One word list: its lexicon entries in order and its English text."""

    gloss: tuple[str, ...]
    text: str


def word_list_text(gloss: Sequence[str]) -> str:
    """The English text of a gloss: written forms, first letter upper-case, a full stop."""
    s = " ".join(lx.surface(g) for g in gloss)
    return s[:1].upper() + s[1:] + "."


def signable_words(corpus: SynthSign) -> list[str]:
    """Lexicon entries a word list may use: not held out by the corpus, and written as one
    word that the dictionary lookup maps back to this entry alone (``fall_season`` is
    ``fall``; an entry whose written form another entry shares is left out)."""
    owners: dict[str, list[str]] = {}
    for w in corpus.lexicon:
        owners.setdefault(normalize_word(lx.surface(w)), []).append(w)
    held = set(corpus.oov_words)
    return [
        w
        for w in corpus.lexicon
        if w not in held
        and " " not in lx.surface(w)
        and normalize_word(lx.surface(w))
        and owners[normalize_word(lx.surface(w))] == [w]
    ]


def word_lists(
    corpus: SynthSign,
    n: int,
    *,
    seed: int = 0,
    exclude: Iterable[str] = (),
    min_words: int = MIN_WORDS,
    max_words: int = MAX_WORDS,
) -> list[WordList]:
    """``n`` distinct word lists over :func:`signable_words` (texts in ``exclude``, compared
    lower-case, and the corpus' own sentences never drawn)."""
    words = signable_words(corpus)
    banned = {t.lower() for t in exclude}
    for split in ("train", "val", "test", "oov"):
        banned |= {s.text.lower() for s in corpus.sentence_objects(split)}
    rng = np.random.default_rng(np.random.SeedSequence([corpus.seed, _SEED_TAG, seed]))
    out: list[WordList] = []
    seen: set[str] = set()
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > 100 * n + 100:
            raise RuntimeError(f"only {len(out)} distinct word lists of {n} could be drawn")
        k = int(rng.integers(min_words, max_words + 1))
        gloss = [words[i] for i in rng.choice(len(words), size=k, replace=False)]
        if k >= 3 and rng.random() < REPEAT_PROB:  # one word said twice
            gloss.insert(int(rng.integers(0, k)), gloss[int(rng.integers(0, k))])
        text = word_list_text(gloss)
        if text.lower() in banned or text in seen:
            continue
        if corpus.estimate_duration(gloss) > corpus.max_seconds:
            continue
        seen.add(text)
        out.append(WordList(tuple(gloss), text))
    return out


def word_list_motions(
    corpus: SynthSign,
    n: int,
    *,
    seed: int = 0,
    exclude: Iterable[str] = (),
    progress: bool = False,
) -> list[Motion]:
    """Rendered word lists (names ``words{seed}_{i:05d}``, ``Motion.text`` the English text),
    each by its own random signer."""
    lists = word_lists(corpus, n, seed=seed, exclude=exclude)
    idx: Iterable[int] = range(len(lists))
    if progress:
        from tqdm import tqdm

        idx = tqdm(idx, desc="render word lists", unit="list")
    segments = []
    for i in idx:
        rng = np.random.default_rng(np.random.SeedSequence([corpus.seed, _SEED_TAG, seed, i]))
        segments.append(corpus.timeline(lists[i].gloss, signer=Signer.sample(rng), rng=rng))
    datas = solve_batched(segments)
    return [
        Motion(d, fps=corpus.fps, text=w.text, name=f"words{seed}_{i:05d}")
        for i, (d, w) in enumerate(zip(datas, lists, strict=True))
    ]


def word_lists_fingerprint(motions: Sequence[Motion], corpus: SynthSign) -> str:
    """``words-<16 hex>``: the base corpus' fingerprint, every list's name and text, and a
    sample of its frames (:func:`robostar_data.fingerprint.frames_digest`)."""
    h = hashlib.sha256(corpus.fingerprint().encode())
    for m in motions:
        h.update(json.dumps([m.name, m.text, int(m.n_frames)]).encode())
        frames_digest(h, m.data)
    return f"words-{h.hexdigest()[:16]}"
