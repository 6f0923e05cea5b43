"""Corpus BLEU-1..4 of back-translated text (sacrebleu), and length resampling for it."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sacrebleu

from robostar_eval.exceptions import InvalidInputError, MismatchError

__all__ = ["corpus_bleu", "resample_to_length"]


def corpus_bleu(hypotheses: Sequence[str], references: Sequence[str]) -> dict[str, float]:
    """Corpus BLEU-n for n = 1..4 (sacrebleu, 13a tokenisation, brevity penalty), in [0, 100].

    BLEU-n is the brevity-penalised geometric mean of the 1..n-gram precisions.
    """
    if len(hypotheses) != len(references):
        raise MismatchError(f"{len(hypotheses)} hypotheses but {len(references)} references")
    if len(hypotheses) == 0:
        raise InvalidInputError("no sentences to score")
    out = {}
    for n in range(1, 5):
        bleu = sacrebleu.metrics.BLEU(max_ngram_order=n, effective_order=False)
        out[f"bleu{n}"] = float(bleu.corpus_score(list(hypotheses), [list(references)]).score)
    return out


def resample_to_length(x: np.ndarray, length: int) -> np.ndarray:
    """Linearly resample a (T, D) sequence to ``length`` frames (end points kept).

    Used for back-translation only: generated motions are brought to the reference length.
    A single-frame input is repeated.
    """
    x = np.asarray(x)
    if x.ndim != 2 or x.shape[0] == 0:
        raise InvalidInputError(f"sequence must be (T>0, D), got {x.shape}")
    if length < 1:
        raise InvalidInputError(f"target length must be >= 1, got {length}")
    T = x.shape[0]
    if length == T:
        return x.copy()
    if T == 1:
        return np.repeat(x, length, axis=0)
    src = np.linspace(0.0, T - 1, length)
    i0 = np.floor(src).astype(np.int64)
    i1 = np.minimum(i0 + 1, T - 1)
    w = (src - i0)[:, None]
    return ((1.0 - w) * x[i0] + w * x[i1]).astype(x.dtype, copy=False)
