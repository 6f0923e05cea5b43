"""SynthSign as text for a speech recogniser's domain language model.

:func:`lm_sentences` gives the sentences of a split (training sentences augmented with the
same grammar's sentences of other seeds, every held-out sentence excluded) and the corpus
vocabulary; :func:`recipe_digest` names that text by its content (a hash of the sentences
and words), so a caller can cache what it builds from it: the name changes exactly when the
text does, not when code around it moves (and, remembered in a memo directory, costs nothing
on a start with unchanged code).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Sequence
from pathlib import Path

from robostar_data.synth import lexicon as lx
from robostar_data.synth.corpus import SynthSign

__all__ = ["DEFAULT_AUGMENT_SEEDS", "lm_sentences", "recipe_digest", "vocabulary"]

# SynthSign seeds whose sentences augment the LM text (38k sentences with seed 0's train).
# More text of the same grammar: 3 seeds -> 12 lowered the val WER 0.29 -> 0.26 (whole) and
# 0.32 -> 0.28 (streamed); 40 seeds gave nothing more.
DEFAULT_AUGMENT_SEEDS: tuple[int, ...] = tuple(range(1, 13))


def _normal(sentence: str) -> str:
    return " ".join(re.findall(r"[a-z0-9']+", sentence.lower().replace("-", " ")))


def vocabulary(corpus: SynthSign) -> list[str]:
    """Written forms of every lexicon entry, their inflections (3rd person, plural), names."""
    words = {lx.surface(w) for w in corpus.lexicon} | set(getattr(lx, "NAMES", ()))
    cats = getattr(lx, "CATEGORIES", {})
    for cat in ("verb_t", "verb_i"):
        words |= {lx.third_person(lx.surface(v)) for v in cats.get(cat, ())}
    for cat in ("person", "animal", "food", "object", "place"):
        words |= {lx.plural(lx.surface(n)) for n in cats.get(cat, ())}
    return sorted(words)


def lm_sentences(
    split: str = "train", *, seed: int = 0, augment_seeds: Sequence[int] = ()
) -> tuple[list[str], list[str]]:
    """Sentences of ``split`` and the corpus vocabulary: ``(sentences, words)``.

    ``words`` are the lexicon's written forms plus the inflections the grammar produces and
    the fingerspelled names, so held-out sentences have no out-of-vocabulary word.
    ``augment_seeds``: for ``split="train"``, also the sentences of corpora with these seeds
    (same grammar and lexicon), minus every sentence of this corpus' val, test and oov splits
    (held-out text never enters the LM).
    """
    corpus = SynthSign(seed=seed)
    sentences = [str(s) for s in corpus.sentences(split)]
    if split == "train" and augment_seeds:
        held = {_normal(s) for name in ("val", "test", "oov") for s in corpus.sentences(name)}
        for other in augment_seeds:
            if int(other) == seed:
                continue
            extra = SynthSign(seed=int(other))
            for name in ("train", "val", "test"):
                sentences += [s for s in extra.sentences(name) if _normal(s) not in held]
    return sentences, vocabulary(corpus)


def recipe_digest(
    *,
    seed: int = 0,
    augment_seeds: Sequence[int] = DEFAULT_AUGMENT_SEEDS,
    memo_dir: str | Path | None = None,
) -> str:
    """A name for ``lm_sentences("train", seed, augment_seeds)``: ``"synthsign-"`` and the
    head of a sha256 over its sentences and words.

    Generating the text takes up to half a minute on a fresh machine (the corpora of every
    seed are rendered), under a second once they are cached. With ``memo_dir`` the name is
    remembered there, keyed by what generates the text (the seeds, numpy's version and this
    package's source), so a later call with the same code reads it back without generating
    anything; changed code generates once more and, if the text is the same, gets the same
    name.
    """
    memo = None
    if memo_dir is not None:
        h = hashlib.sha256(json.dumps([seed, list(augment_seeds), _numpy_version()]).encode())
        for path in sorted(Path(__file__).parent.glob("*.py")):
            h.update(b"\0" + path.name.encode() + b"\0" + path.read_bytes())
        memo = Path(memo_dir) / f"lm-text-name-{h.hexdigest()[:16]}.txt"
        if memo.is_file():
            name = memo.read_text().strip()
            if name.startswith("synthsign-"):
                return name
    sentences, words = lm_sentences("train", seed=seed, augment_seeds=augment_seeds)
    digest = hashlib.sha256(json.dumps([sentences, words], ensure_ascii=False).encode())
    name = "synthsign-" + digest.hexdigest()[:16]
    if memo is not None:
        memo.parent.mkdir(parents=True, exist_ok=True)
        tmp = memo.with_name(f"{memo.name}.{os.getpid()}.tmp")
        tmp.write_text(name + "\n")
        os.replace(tmp, memo)  # a concurrent reader sees no file or the whole name
    return name


def _numpy_version() -> str:
    import numpy as np

    return np.__version__
