"""More training sentences for SynthSign: other seeds of the same sign language.

``SynthSign(seed=k)`` for k != 0 draws new sentences from the same grammar over the same
lexicon, with the same word -> sign inventory (``lexicon_seed`` is shared) and new signers. Its
sentences are used as extra *training* data for a seed-0 model, minus every sentence whose
English text or gloss is one of seed 0's validation, test or out-of-vocabulary sentences, so
the held-out splits stay unseen (as combinations of seen words; held-out words are excluded by
construction, since seed 0's OOV words may appear in other seeds: those sentences are dropped
too). The speech front end's domain LM augments its text the same way.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from robostar_core.motion import Motion
from robostar_data.synth.corpus import SPLITS, SynthSign
from robostar_data.synth.grammar import gloss_string

__all__ = ["augmentation_motions", "held_out_keys"]


def held_out_keys(corpus: SynthSign) -> tuple[set[str], set[str], set[str]]:
    """(texts, glosses, words) of ``corpus``' val / test / oov splits that training must not see
    (the words: the corpus' held-out OOV words and names)."""
    texts, glosses = set(), set()
    for split in ("val", "test", "oov"):
        for s in corpus.sentence_objects(split):
            texts.add(s.text.lower())
            glosses.add(gloss_string(s.gloss))
    words = set(corpus.oov_words) | {f"fs-{n}" for n in corpus.oov_names}
    return texts, glosses, words


def augmentation_motions(
    base: SynthSign,
    seeds: Iterable[int],
    *,
    cache_dir: str | Path | None = None,
    splits: Sequence[str] = ("train", "val", "test"),
    progress: bool = False,
) -> tuple[list[Motion], dict[str, str]]:
    """Motions of the sentences of other seeds that ``base``'s held-out splits do not contain.

    Returns the motions (names ``synth{seed}_{split}_{i:05d}``) and the fingerprint of each
    corpus used (``{"synthsign<seed>": fingerprint}``), for the trained model's provenance.
    """
    texts, glosses, words = held_out_keys(base)
    out: list[Motion] = []
    used: dict[str, str] = {}
    for seed in seeds:
        if int(seed) == base.seed:
            continue
        corpus = (
            SynthSign.cached(cache_dir, int(seed), progress=progress)
            if cache_dir is not None
            else SynthSign(int(seed))
        )
        used[f"synthsign{seed}"] = corpus.fingerprint()
        for split in splits:
            if split not in SPLITS:
                continue
            for s, m in zip(corpus.sentence_objects(split), corpus.split(split), strict=True):
                if s.text.lower() in texts or gloss_string(s.gloss) in glosses:
                    continue
                if words & set(s.gloss):
                    continue
                out.append(Motion(m.data, fps=m.fps, text=m.text, name=f"synth{seed}_{m.name}"))
    return out, used
