"""Sign check: every dictionary word of the sentence is signed, or its sign is put in.

The generator reads every dictionary word's sign as a cue, yet it can still leave a word out,
more often when the word order is one it has not seen. A person watching the robot then loses
that word. The sign check makes the product sign every word the dictionary knows:

1. once the token pyramid of a sentence is complete, its finest tokens are decoded to motion;
2. each distinct dictionary word of the sentence (the retriever's lookup, every word, not only
   the first K cued ones) is searched in it: its prototype's tokens (the cue, decoded once) by
   subsequence DTW over joint rotations (:mod:`robostar_core.motion.sign_search`), against
   ``n_distractors`` other dictionary signs (one draw per sentence); the word is **signed**
   when at most ``tolerance`` of them match better than its own sign;
3. each missing word's prototype tokens are inserted into the finest scale: after the latest
   match of the sentence's signed words that precede it in the text (else before the earliest
   of those that follow it, else after the opening rest), never before ``earliest`` (the tokens
   already published) nor into the closing rest; the coarser scales are rebuilt from the new
   finest scale (:func:`~robostar_generator.tokenizer.pyramid.build_pyramid`), so the pyramid
   stays a pyramid.

While streaming (:func:`robostar_generator.token_stream.token_stream`), chunks are published
as they come until ``hold_tokens`` finest tokens are out (the first final frames are as early
as without the check); the rest waits for the check and goes out in one complete message,
possibly with a longer finest scale. Measured on 20 SynthSign test sentences, one CPU thread,
30 distractors (medians, ``scripts/bench_sign_check.py``): the first 4 finest tokens after
0.05 s with the check and without, the complete message after 0.60-0.66 s instead of
0.25-0.27 s (the published 8 tokens cover 1.3 s of motion, so the robot does not wait).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from robostar_core.motion.sign_search import SignFeatures, search, sign_features

__all__ = ["Insertion", "SignCheck", "WordMatch"]

PARTS = ("body", "left_hand", "right_hand")


@dataclass(frozen=True)
class WordMatch:
    """One dictionary word of the sentence searched in the motion.

    Attributes:
        key: dictionary key; index: position among the sentence's distinct keys.
        rank: distractors that match better than its own sign (0 = its own is best).
        signed: ``rank <= tolerance``.
        start, end: the frames its best match spans (start estimated from the sign's length).
    """

    key: str
    index: int
    rank: int
    signed: bool
    start: int
    end: int


@dataclass(frozen=True)
class Insertion:
    """A missing word's sign put into the finest scale: ``tokens`` tokens before ``token``
    (a position of the finest scale as generated)."""

    key: str
    token: int
    tokens: int


class SignCheck:
    """Finds the dictionary words a generated motion leaves out and puts their signs in.

    Args:
        tokenizer: the generator's :class:`~robostar_generator.tokenizer.MotionTokenizer`
            (decodes the prototypes and the sentence; its quantizers rebuild the pyramid).
        retriever: the generator's :class:`~robostar_generator.model.retrieval.SignRetriever`
            (the dictionary: lookup and prototype tokens).
        n_distractors: other signs each word is compared with.
        tolerance: distractors allowed to match better than the word's own sign.
        hold_tokens: finest tokens published before the check decides (streaming).
        rest_tokens: finest tokens of opening and closing rest nothing is inserted into.
        seed: seed of the distractor draw (one draw per sentence, seeded by its words).
        space: feature space of the search (:func:`robostar_core.motion.sign_search.
            sign_features`; joint rotations by default: a sign's prototype and the generated
            motion come from different signers' proportions).
    """

    def __init__(
        self,
        tokenizer: Any,
        retriever: Any,
        *,
        n_distractors: int = 30,
        tolerance: int = 1,
        hold_tokens: int = 8,
        rest_tokens: int = 2,
        seed: int = 0,
        space: str = "rotations",
    ) -> None:
        if retriever is None or len(retriever) < 2:
            raise ValueError("the sign check needs a sign dictionary of at least 2 words")
        if n_distractors < 1 or tolerance < 0 or hold_tokens < 0 or rest_tokens < 0:
            raise ValueError(
                f"need n_distractors >= 1 and tolerance, hold_tokens, rest_tokens >= 0; got "
                f"{n_distractors}, {tolerance}, {hold_tokens}, {rest_tokens}"
            )
        self.tokenizer = tokenizer
        self.retriever = retriever
        self.n_distractors = int(n_distractors)
        self.tolerance = int(tolerance)
        self.hold_tokens = int(hold_tokens)
        self.rest_tokens = int(rest_tokens)
        self.seed = int(seed)
        self.space = space
        self._keys = sorted(retriever.prototypes)
        self._features: dict[str, SignFeatures] = {}

    # --- the dictionary ---------------------------------------------------------------------
    def words(self, text: str) -> list[str]:
        """The distinct dictionary keys of ``text``, in order of first occurrence."""
        keys = (self.retriever.lookup(w) for w in str(text).split())
        return list(dict.fromkeys(k for k in keys if k is not None))

    def decode(self, finest: Mapping[str, np.ndarray]) -> np.ndarray:
        """(4L, 133) motion [rad] of finest tokens ``{part: (L,)}``."""
        L = len(finest[PARTS[0]])
        batch = {p: torch.as_tensor(np.asarray(finest[p]), dtype=torch.long)[None] for p in PARTS}
        with torch.no_grad():
            out = self.tokenizer.decode(batch, [L])
        return out[0, : L * int(self.tokenizer.factor)].cpu().numpy()

    def _query(self, key: str) -> SignFeatures:
        """Features of a word's sign: its prototype's tokens decoded (once, then cached)."""
        if key not in self._features:
            sign = self.decode(self.retriever.prototypes[key])
            self._features[key] = sign_features(sign, space=self.space)
        return self._features[key]

    def _distractors(self, words: list[str]) -> list[str]:
        """One draw of other signs for the whole sentence (seeded by its words)."""
        exclude = set(words)
        pool = [k for k in self._keys if k not in exclude]
        rng = np.random.default_rng([self.seed, zlib.crc32(" ".join(sorted(exclude)).encode())])
        n = min(self.n_distractors, len(pool))
        return [pool[i] for i in rng.choice(len(pool), size=n, replace=False)]

    # --- the check --------------------------------------------------------------------------
    def find(self, motion: np.ndarray, text: str) -> list[WordMatch]:
        """Every dictionary word of ``text`` searched in ``motion`` (T, 133)."""
        words = self.words(text)
        if not words:
            return []
        series = sign_features(motion, space=self.space)
        others = self._distractors(words)
        cost, end = search([self._query(k) for k in [*words, *others]], series)
        out = []
        for i, w in enumerate(words):
            rank = int(np.sum(cost[len(words) :] < cost[i]))
            n = len(self._query(w)[0])
            e = int(end[i])
            out.append(WordMatch(w, i, rank, rank <= self.tolerance, max(0, e - n + 1), e))
        return out

    def plan(
        self, matches: list[WordMatch], n_tokens: int, *, earliest: int = 0
    ) -> list[Insertion]:
        """Where each missing word's sign goes in a finest scale of ``n_tokens`` tokens."""
        f = int(self.tokenizer.factor)
        lo = max(int(earliest), self.rest_tokens)
        hi = max(lo, n_tokens - self.rest_tokens)
        signed = [m for m in matches if m.signed]
        out = []
        for m in matches:
            if m.signed:
                continue
            before = [s.end for s in signed if s.index < m.index]
            after = [s.start for s in signed if s.index > m.index]
            if before:
                token = math.ceil((max(before) + 1) / f)
            elif after:
                token = min(after) // f
            else:
                token = lo
            n = len(self.retriever.prototypes[m.key][PARTS[0]])
            out.append(Insertion(m.key, min(max(token, lo), hi), n))
        return sorted(out, key=lambda x: x.token)  # stable: text order at one position

    def amend(
        self, finest: Mapping[str, np.ndarray], text: str, *, earliest: int = 0
    ) -> tuple[dict[str, np.ndarray], list[Insertion]]:
        """Finest tokens ``{part: (L,)}`` with every missing word's sign put in, and where."""
        finest = {p: np.asarray(finest[p], dtype=np.int64) for p in PARTS}
        L = len(finest[PARTS[0]])
        inserts = self.plan(self.find(self.decode(finest), text), L, earliest=earliest)
        if not inserts:
            return finest, []
        out: dict[str, np.ndarray] = {}
        for p in PARTS:
            pieces, prev = [], 0
            for ins in inserts:
                pieces += [finest[p][prev : ins.token], self.retriever.prototypes[ins.key][p]]
                prev = ins.token
            out[p] = np.concatenate([*pieces, finest[p][prev:]]).astype(np.int64)
        return out, inserts

    def pyramid(
        self, finest: Mapping[str, np.ndarray], divisors: tuple[int, ...]
    ) -> list[dict[str, np.ndarray]]:
        """Every scale of the pyramid of ``finest`` (coarse to fine, ``{part: (L_m,)}``)."""
        from robostar_generator.tokenizer.pyramid import build_pyramid

        L = len(finest[PARTS[0]])
        tokens = {p: torch.as_tensor(np.asarray(finest[p]), dtype=torch.long)[None] for p in PARTS}
        pyr = build_pyramid(tokens, [L], self.tokenizer.quantizers, divisors)
        return [{p: t.cpu().numpy().astype(np.int64) for p, t in s.items()} for s in pyr.sample(0)]
