"""Linear interpolation of two ARPA backoff language models (the domain LM and the generic one).

The domain model knows the project's sentences; the generic en-us model that pocketsphinx
ships knows English. Their mixture keeps both:

    P(w | h) = lambda * P_domain(w | h) + (1 - lambda) * P_generic(w | h)

over the union of their vocabularies (an open vocabulary: every generic word plus every corpus
word). Written as one ARPA backoff model the way static interpolation is usually done (as
SRILM's ``ngram -mix-lm``): every n-gram listed in either model stores its mixed probability,
both models evaluated with their own backoff; each context's backoff weight is then
recomputed so that its distribution sums to one:

    bow(h) = (1 - sum_{w listed after h} P(w | h)) / (1 - sum_{w listed after h} P(w | h'))

with ``h'`` the context without its first word. For listed n-grams the file is exact; an
unlisted word after ``h`` gets ``bow(h) * P(w | h')``, the backoff approximation of the
mixture.

Both models are read from ARPA files. (The generic model the pocketsphinx wheel ships,
``en-us.lm.bin``, is binary, and pocketsphinx 5.1.1's ARPA writer crashes on it while writing
its trigrams, so a generic ARPA model has to come from elsewhere.)
"""

from __future__ import annotations

import math
import sys
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from robostar_asr.exceptions import LanguageModelError

__all__ = ["ArpaModel", "mix", "read_arpa"]

_FLOOR = -99.0  # log10 of "never" in ARPA files
_LN10 = math.log(10.0)


@dataclass
class ArpaModel:
    """An ARPA backoff model: ``grams[n-1][ngram] = (log10 P, log10 backoff)``.

    N-grams are tuples of words. Backoff weights are 0.0 (weight 1) where a file gives none.
    """

    grams: list[dict[tuple[str, ...], tuple[float, float]]]

    @property
    def order(self) -> int:
        return len(self.grams)

    @property
    def vocabulary(self) -> set[str]:
        return {ng[0] for ng in self.grams[0]}

    def log10_prob(self, ngram: tuple[str, ...]) -> float:
        """log10 P(last word | the words before it), with backoff; -99 for an unknown word."""
        ngram = ngram[-self.order :]
        bow = 0.0
        while ngram:
            hit = self.grams[len(ngram) - 1].get(ngram)
            if hit is not None:
                return hit[0] + bow
            ctx = self.grams[len(ngram) - 2].get(ngram[:-1]) if len(ngram) > 1 else None
            if ctx is not None:
                bow += ctx[1]
            ngram = ngram[1:]
        return _FLOOR

    def write(self, path: str | Path) -> Path:
        """Write as an ARPA file (6 decimals)."""
        path = Path(path)
        with open(path, "w", encoding="utf-8") as f:
            f.write("\\data\\\n")
            for n, g in enumerate(self.grams, start=1):
                f.write(f"ngram {n}={len(g)}\n")
            for n, g in enumerate(self.grams, start=1):
                f.write(f"\n\\{n}-grams:\n")
                last = n == self.order
                for ng in sorted(g):
                    lp, bo = g[ng]
                    words = " ".join(ng)
                    f.write(f"{lp:.6f}\t{words}\n" if last else f"{lp:.6f}\t{words}\t{bo:.6f}\n")
            f.write("\n\\end\\\n")
        return path


def read_arpa(path: str | Path) -> ArpaModel:
    """Read an ARPA file.

    Raises:
        LanguageModelError: missing file, no ``\\data\\`` header, or malformed lines.
    """
    path = Path(path)
    if not path.is_file():
        raise LanguageModelError(f"ARPA file {str(path)!r} does not exist")
    grams: list[dict[tuple[str, ...], tuple[float, float]]] = []
    order = 0
    n = 0
    with open(path, encoding="utf-8", errors="replace") as f:
        for raw in f:
            line = raw.strip()
            if not line:
                continue
            if line.startswith("ngram ") and "=" in line:
                order = max(order, int(line[6:].split("=")[0]))
                continue
            if line.startswith("\\") and line.endswith("-grams:"):
                n = int(line[1:].split("-")[0])
                while len(grams) < n:
                    grams.append({})
                continue
            if line in ("\\data\\", "\\end\\") or n == 0:
                continue
            parts = line.split()
            if len(parts) < n + 1:
                raise LanguageModelError(f"{path}: malformed {n}-gram line {line[:80]!r}")
            bo = float(parts[n + 1]) if len(parts) > n + 1 else 0.0
            key = tuple(sys.intern(w) for w in parts[1 : n + 1])  # words shared, not copied
            grams[n - 1][key] = (float(parts[0]), bo)
    if not grams or order == 0:
        raise LanguageModelError(f"{path} is not an ARPA file (no \\data\\ section)")
    return ArpaModel(grams)


def _log10_sum_exp(values: list[float]) -> float:
    return math.log10(math.fsum(10.0**v for v in values)) if values else _FLOOR


def mix(domain: ArpaModel, generic: ArpaModel, weight: float) -> ArpaModel:
    """The interpolated model, ``weight`` = lambda on the domain model (0 < weight < 1).

    Raises:
        LanguageModelError: a weight outside (0, 1).
    """
    if not 0.0 < weight < 1.0:
        raise LanguageModelError(f"interpolation weight must be in (0, 1), got {weight}")
    lw_d, lw_g = math.log10(weight), math.log10(1.0 - weight)
    order = max(domain.order, generic.order)
    mixed: list[dict[tuple[str, ...], tuple[float, float]]] = []
    for n in range(1, order + 1):
        keys = set(domain.grams[n - 1]) if n <= domain.order else set()
        if n <= generic.order:
            keys |= set(generic.grams[n - 1])
        level: dict[tuple[str, ...], tuple[float, float]] = {}
        for ng in keys:
            pd, pg = domain.log10_prob(ng), generic.log10_prob(ng)
            terms = [v for v in (lw_d + pd, lw_g + pg) if v > _FLOOR / 2]
            level[ng] = (_log10_sum_exp(terms) if terms else _FLOOR, 0.0)
        if n == 1 and ("<s>",) in level:
            level[("<s>",)] = (_FLOOR, 0.0)  # never predicted
        mixed.append(level)
    # backoff weights: each context's listed successors and their lower-order probabilities
    model = ArpaModel(mixed)
    for n in range(2, order + 1):
        listed: dict[tuple[str, ...], list[tuple[str, ...]]] = defaultdict(list)
        for ng in mixed[n - 1]:
            listed[ng[:-1]].append(ng)
        parents = mixed[n - 2]
        for ctx, succ in listed.items():
            if ctx not in parents:
                raise LanguageModelError(f"context {' '.join(ctx)!r} missing at order {n - 1}")
            high = math.fsum(10.0 ** mixed[n - 1][ng][0] for ng in succ)
            low = math.fsum(10.0 ** model.log10_prob(ng[1:]) for ng in succ)
            num, den = max(1.0 - high, 1e-12), max(1.0 - low, 1e-12)
            parents[ctx] = (parents[ctx][0], math.log10(num / den))
    return model
