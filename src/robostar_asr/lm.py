"""Interpolated Kneser-Ney n-gram language model, written as an ARPA backoff file.

The model (Chen & Goodman 1998, interpolated KN with one absolute discount per order):

- highest order ``N``, raw counts ``c``:
  ``P(w|h) = max(c(hw) - D_N, 0) / c(h.) + gamma(h) * P_{N-1}(w|h')``,
  ``gamma(h) = D_N * N1+(h.) / c(h.)``, ``h'`` = ``h`` without its first word;
- lower orders use continuation counts ``N1+(.hw)`` (distinct left neighbours) instead of
  ``c``, except n-grams starting with ``<s>``, which keep raw counts (they have no left
  neighbour);
- the unigram level interpolates with a *base* distribution instead of the uniform one:
  ``P_1(w) = (1 - lambda) * KN_1(w) + lambda * P_open(w)``, where ``KN_1`` backs off to
  the uniform distribution over the domain vocabulary (corpus words plus any extra
  lexicon words), and ``P_open`` is an optional open-vocabulary distribution (the
  generic LM's unigrams, see ``generic_unigrams``) carrying ``lambda`` = ``open_weight``
  of the mass. That is the fallback for open speech: out-of-domain words stay
  recognisable at unigram cost instead of being forced onto domain words.
- discounts ``D_n = n1 / (n1 + 2 n2)`` from the count-of-counts of each order.

In backoff form, a seen n-gram stores its interpolated probability and a context stores
``gamma(h)`` as its backoff weight, so the ARPA file defines exactly the distribution above
(``prob`` evaluates it and sums to one over the vocabulary plus ``</s>``).

CLI (builds the adapted LM *and* its pronunciation dictionary, see ``adapted``)::

    python -m robostar_asr.lm --sentences train.txt --out DIR [--order 3] [--open-weight 0.05]
"""

from __future__ import annotations

import argparse
import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from robostar_asr.exceptions import LanguageModelError
from robostar_asr.text import words as normalized_words

__all__ = [
    "BOS",
    "EOS",
    "KneserNeyLM",
    "generic_unigrams",
    "main",
]

BOS, EOS = "<s>", "</s>"
_SPECIAL = {BOS, EOS, "<unk>", "<UNK>"}
_MIN_PROB = 1e-99


def _discount(counts: Iterable[int]) -> float:
    cc = Counter(c for c in counts if c <= 2)
    n1, n2 = cc[1], cc[2]
    if n1 == 0 or n2 == 0:
        return 0.5
    return min(max(n1 / (n1 + 2 * n2), 0.05), 0.95)


@dataclass
class KneserNeyLM:
    """A fitted interpolated Kneser-Ney model in backoff form (build with ``fit``).

    Attributes:
        order: n-gram order N.
        probs: per order n (index n-1), n-gram tuple -> interpolated probability.
        backoffs: per order n, context tuple (length n) -> backoff weight gamma.
        discounts: D_n per order.
    """

    order: int
    probs: list[dict[tuple[str, ...], float]]
    backoffs: list[dict[tuple[str, ...], float]]
    discounts: list[float]
    vocabulary: frozenset[str] = field(default_factory=frozenset)

    @classmethod
    def fit(
        cls,
        sentences: Iterable[str],
        *,
        order: int = 3,
        extra_words: Iterable[str] = (),
        open_unigrams: Mapping[str, float] | None = None,
        open_weight: float = 0.0,
    ) -> KneserNeyLM:
        """Estimate the model from raw sentences (normalised with ``text.normalize``).

        Args:
            sentences: training text, one sentence per item; empty ones are skipped.
            order: N >= 1.
            extra_words: vocabulary without corpus counts (e.g. the sign lexicon's words);
                they get the uniform share of the unigram discount mass.
            open_unigrams: word -> probability of an open-vocabulary distribution (need
                not be normalised; it is renormalised over its words).
            open_weight: lambda in [0, 1): the unigram mass given to ``open_unigrams``.
        """
        if isinstance(order, bool) or not isinstance(order, int) or order < 1:
            raise LanguageModelError(f"order must be an integer >= 1, got {order!r}")
        if not 0.0 <= open_weight < 1.0:
            raise LanguageModelError(f"open_weight must be in [0, 1), got {open_weight!r}")
        if open_weight > 0 and not open_unigrams:
            raise LanguageModelError("open_weight > 0 needs a non-empty open_unigrams mapping")
        sents = [normalized_words(s) for s in sentences]
        sents = [s for s in sents if s]
        if not sents:
            raise LanguageModelError("the corpus has no non-empty sentence")

        # raw counts of every order, with one <s> of left padding (ARPA convention)
        raw: list[Counter[tuple[str, ...]]] = [Counter() for _ in range(order)]
        for s in sents:
            toks = [BOS, *s, EOS]
            for n in range(1, order + 1):
                for i in range(len(toks) - n + 1):
                    g = tuple(toks[i : i + n])
                    if g == (BOS,):
                        continue
                    raw[n - 1][g] += 1
        # counts used at each order: raw for N and for <s>-initial n-grams, else continuation
        used: list[Counter[tuple[str, ...]]] = [Counter() for _ in range(order)]
        used[order - 1] = raw[order - 1]
        for n in range(order - 1, 0, -1):
            cont: Counter[tuple[str, ...]] = Counter()
            for g in raw[n]:  # n-grams of order n+1
                cont[g[1:]] += 1
            for g, c in raw[n - 1].items():
                used[n - 1][g] = c if g[0] == BOS else cont[g]
        discounts = [_discount(used[n].values()) for n in range(order)]

        domain_vocab = {w for s in sents for w in s} | set(normalized_words(" ".join(extra_words)))
        open_dist: dict[str, float] = {}
        if open_weight > 0 and open_unigrams:
            items = {w: p for w, p in open_unigrams.items() if w not in _SPECIAL and p > 0}
            z = sum(items.values())
            if z <= 0:
                raise LanguageModelError("open_unigrams has no positive probability")
            open_dist = {w: p / z for w, p in items.items()}
        vocab = domain_vocab | set(open_dist)

        probs: list[dict[tuple[str, ...], float]] = [dict() for _ in range(order)]
        backoffs: list[dict[tuple[str, ...], float]] = [dict() for _ in range(order)]

        # unigrams: KN with a uniform base over the domain vocabulary (+ </s>), then the mix
        D1 = discounts[0]
        u = used[0]
        total = sum(u.values())
        gamma1 = D1 * len(u) / total
        uniform = 1.0 / (len(domain_vocab) + 1)
        for w in [*domain_vocab, EOS]:
            kn = max(u.get((w,), 0) - D1, 0.0) / total + gamma1 * uniform
            probs[0][(w,)] = (1.0 - open_weight) * kn
        for w, p in open_dist.items():
            probs[0][(w,)] = probs[0].get((w,), 0.0) + open_weight * p

        # higher orders
        for n in range(2, order + 1):
            D = discounts[n - 1]
            ctx_total: dict[tuple[str, ...], int] = defaultdict(int)
            ctx_types: dict[tuple[str, ...], int] = defaultdict(int)
            for g, c in used[n - 1].items():
                ctx_total[g[:-1]] += c
                ctx_types[g[:-1]] += 1
            gamma = {h: D * ctx_types[h] / ctx_total[h] for h in ctx_total}
            model = cls(n - 1, probs[: n - 1], backoffs[: n - 1], discounts[: n - 1])
            for g, c in used[n - 1].items():
                h = g[:-1]
                lower = model._prob(g[-1], g[1:-1])
                probs[n - 1][g] = max(c - D, 0.0) / ctx_total[h] + gamma[h] * lower
            backoffs[n - 2].update(gamma)  # contexts are (n-1)-grams
        return cls(order, probs, backoffs, discounts, frozenset(vocab))

    # --- evaluation ---------------------------------------------------------------------
    def _prob(self, word: str, context: tuple[str, ...]) -> float:
        context = context[max(0, len(context) - self.order + 1) :]
        weight = 1.0
        while True:
            g = (*context, word)
            p = self.probs[len(g) - 1].get(g) if len(g) <= self.order else None
            if p is not None:
                return weight * p
            if not context:
                return 0.0
            weight *= self.backoffs[len(context) - 1].get(context, 1.0)
            context = context[1:]

    def prob(self, word: str, context: Iterable[str] = ()) -> float:
        """P(word | context); 0 for a word outside the vocabulary. ``<s>`` may start context."""
        return self._prob(word, tuple(context))

    def sentence_logprob(self, sentence: str) -> float:
        """log10 P(sentence </s> | <s>); -inf if a word is out of vocabulary."""
        toks = [BOS, *normalized_words(sentence), EOS]
        total = 0.0
        for i in range(1, len(toks)):
            p = self._prob(toks[i], tuple(toks[max(0, i - self.order + 1) : i]))
            if p <= 0:
                return -math.inf
            total += math.log10(p)
        return total

    def perplexity(self, sentences: Iterable[str]) -> float:
        """Per-token perplexity (words + </s>) over ``sentences``; inf if any OOV word."""
        lp, n = 0.0, 0
        for s in sentences:
            lp += self.sentence_logprob(s)
            n += len(normalized_words(s)) + 1
        if n == 0:
            raise LanguageModelError("perplexity of an empty set of sentences")
        return 10 ** (-lp / n)

    # --- ARPA ---------------------------------------------------------------------------
    def write_arpa(self, path: str | Path) -> Path:
        """Write the model as an ARPA backoff file (log10 probabilities and weights)."""
        path = Path(path)
        grams = [dict(self.probs[0])]
        grams[0][(BOS,)] = 0.0  # <s> is never predicted: ARPA convention -99
        grams += [dict(p) for p in self.probs[1:]]
        with open(path, "w", encoding="utf-8") as f:
            f.write("\\data\\\n")
            for n, g in enumerate(grams, start=1):
                f.write(f"ngram {n}={len(g)}\n")
            for n, g in enumerate(grams, start=1):
                f.write(f"\n\\{n}-grams:\n")
                bows = self.backoffs[n - 1] if n < self.order else {}
                for ng in sorted(g):
                    p = g[ng]
                    lp = -99.0 if p <= _MIN_PROB else math.log10(p)
                    line = f"{lp:.6f}\t{' '.join(ng)}"
                    if ng in bows:
                        line += f"\t{math.log10(max(bows[ng], _MIN_PROB)):.6f}"
                    elif n < self.order and ng == (BOS,):
                        line += "\t0.000000"
                    f.write(line + "\n")
            f.write("\n\\end\\\n")
        return path


def generic_unigrams(
    words: Iterable[str], *, top_k: int | None = 20000, lm_path: str | Path | None = None
) -> dict[str, float]:
    """Unigram probabilities P(w) of the generic LM for ``words`` (default LM: the wheel's
    ``en-us.lm.bin``), keeping the ``top_k`` most probable words the LM knows.

    Words with symbols other than letters and apostrophes are dropped.
    """
    import pocketsphinx as ps

    path = Path(lm_path) if lm_path else Path(ps.get_model_path()) / "en-us" / "en-us.lm.bin"
    if not path.is_file():
        raise LanguageModelError(f"generic LM {str(path)!r} does not exist")
    logmath = ps.LogMath()  # must outlive the model (pocketsphinx keeps a pointer)
    lm = ps.NGramModel(ps.Config(loglevel="FATAL"), logmath, str(path))
    zero = logmath.get_zero()
    out: dict[str, float] = {}
    for w in dict.fromkeys(words):
        if w in _SPECIAL or not w.replace("'", "").isalpha() or not w.islower():
            continue
        score = lm.prob([w])
        if score > zero // 2:  # unknown words score about logmath zero
            out[w] = logmath.exp(score)
    ranked = sorted(out.items(), key=lambda kv: -kv[1])
    if top_k is not None:
        ranked = ranked[:top_k]
    return dict(ranked)


def main(argv: list[str] | None = None) -> int:
    """CLI: build the adapted ARPA LM + pronunciation dictionary from a sentence file."""
    from robostar_asr.adapted import AdaptedModelConfig, build_adapted_model
    from robostar_asr.domain import DomainText

    p = argparse.ArgumentParser(
        prog="python -m robostar_asr.lm",
        description="Build the domain-adapted Kneser-Ney LM (ARPA) and pronunciation dict.",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--sentences", type=Path, help="text file, one sentence per line")
    src.add_argument(
        "--domain",
        type=Path,
        help="domain text JSON (sentences + words; `python -m robostar.domain` writes SynthSign's)",
    )
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--order", type=int, default=3, help="n-gram order (default 3)")
    p.add_argument(
        "--open-weight",
        type=float,
        default=AdaptedModelConfig.open_weight,
        help="unigram mass of the generic open vocabulary (0 = closed domain vocabulary)",
    )
    p.add_argument(
        "--open-vocab",
        type=int,
        default=AdaptedModelConfig.open_vocab_size,
        help="number of generic words in the open vocabulary",
    )
    args = p.parse_args(argv)
    if args.sentences is not None:
        sentences = [ln for ln in args.sentences.read_text(encoding="utf-8").splitlines()]
        extra: list[str] = []
    else:
        domain = DomainText.load(args.domain)
        sentences, extra = list(domain.sentences), list(domain.words)
    cfg = AdaptedModelConfig(
        order=args.order, open_weight=args.open_weight, open_vocab_size=args.open_vocab
    )
    model = build_adapted_model(sentences, args.out, extra_words=extra, config=cfg)
    print(f"wrote {model.lm_path} and {model.dict_path} ({model.n_generated} espeak-ng words)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
