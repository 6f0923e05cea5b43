"""The out-of-grammar evaluation set: English a user might type that SynthSign's grammar never
produces, fixed and versioned.

Five kinds of sentence over the seed-0 corpus' signable words
(:func:`robostar_data.synth.word_lists.signable_words`), drawn once with a fixed seed
and shipped as ``sets/out_of_grammar_v1.json`` (a test checks that this code still draws exactly
that file, so the set cannot drift; a new draw is a new version):

* ``random_order``: 3-6 words in random order ("Fish son bread chair cookie.");
* ``english_order``: the signs of a SynthSign *test* sentence, in the English sentence's word
  order and without its function words ("They will sing at the meeting tomorrow." ->
  "They sing meeting tomorrow.", where the grammar signs TOMORROW MEETING THEY SING);
* ``long_list``: 9-12 words;
* ``repeated``: 3-5 words, one of them said twice;
* ``with_name``: 2-4 words next to a name the dictionary lacks (fingerspelled by the product).

Its reference motion is the corpus renderer's word-by-word rendering of the sentence in its
written order (:func:`robostar_baselines.lexicon.synthsign_renderer_lookup`; names
fingerspelled), so DTW, the own-sentence test and word recall compare against what a signer
asked to sign these words in this order would do. ``scripts/evaluate.py --synth --split
out_of_grammar`` scores it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["CATEGORIES", "SET_PATH", "SET_VERSION", "draw_set", "load_set"]

SET_VERSION = 1
SET_PATH = Path(__file__).with_name("sets") / f"out_of_grammar_v{SET_VERSION}.json"
CATEGORIES = {  # category -> (sentences, min words, max words)
    "random_order": (16, 3, 6),
    "english_order": (14, 0, 0),
    "long_list": (10, 9, 12),
    "repeated": (10, 3, 5),
    "with_name": (10, 2, 4),
}
_SEED = 20261222
_NAMES = ("Maria", "Tom", "Lena", "Omar", "Yuki", "Pedro", "Nina", "Ravi", "Ingrid", "Kofi")


def draw_set(corpus) -> dict:
    """Draw the set from a SynthSign corpus (seed 0 for the shipped file): a JSON-able dict
    ``{"version", "corpus_fingerprint", "sentences": [{"text", "category", "gloss"}]}``."""
    from robostar_data.synth import lexicon as lx
    from robostar_data.synth.word_lists import signable_words, word_list_text

    words = signable_words(corpus)
    ok = set(words)
    banned = {s.text.lower() for sp in ("train", "val", "test", "oov")
              for s in corpus.sentence_objects(sp)}  # fmt: skip
    rng = np.random.default_rng(_SEED)
    out: list[dict] = []
    seen: set[str] = set()

    def add(category: str, gloss: list[str], text: str | None = None) -> bool:
        text = text or word_list_text(gloss)
        if text.lower() in banned or text in seen:
            return False
        seen.add(text)
        out.append({"text": text, "category": category, "gloss": list(gloss)})
        return True

    def draw(k_min: int, k_max: int) -> list[str]:
        k = int(rng.integers(k_min, k_max + 1))
        return [words[i] for i in rng.choice(len(words), size=k, replace=False)]

    for category, (n, k_min, k_max) in CATEGORIES.items():
        made = 0
        if category == "english_order":
            for s in corpus.sentence_objects("test"):
                if made == n:
                    break
                signs = [g for g in s.gloss if g in ok]
                if len(signs) < 3 or len(signs) != len(s.gloss):
                    continue  # names or held-out words: not this category
                written = {lx.surface(g): g for g in signs}
                order = [written[w] for w in s.words if w in written]
                if sorted(order) != sorted(signs) or order == signs:
                    continue  # a sign not written as itself, or English order = sign order
                made += add(category, order)
            continue
        while made < n:
            gloss = draw(k_min, k_max)
            if category == "repeated":
                at = int(rng.integers(0, len(gloss) + 1))
                gloss.insert(at, gloss[int(rng.integers(0, len(gloss)))])
            if category == "with_name":
                name = _NAMES[made % len(_NAMES)]
                at = int(rng.integers(0, len(gloss) + 1))
                text = word_list_text([*gloss[:at], "\0", *gloss[at:]]).replace("\0", name)
                text = text[:1].upper() + text[1:]
                made += add(category, [*gloss[:at], f"fs-{name.lower()}", *gloss[at:]], text)
                continue
            made += add(category, gloss)
    return {
        "version": SET_VERSION,
        "corpus_fingerprint": corpus.fingerprint(),
        "sentences": out,
    }


def load_set(path: str | Path = SET_PATH) -> dict:
    """The shipped set (or another version's file)."""
    data = json.loads(Path(path).read_text())
    if not isinstance(data, dict) or not isinstance(data.get("sentences"), list):
        raise ValueError(f"{path} is not an out-of-grammar set (no 'sentences' list)")
    return data
