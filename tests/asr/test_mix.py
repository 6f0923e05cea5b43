"""Interpolated ARPA models: exact on listed n-grams, normalised in every context, read by
pocketsphinx with the same probabilities."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from robostar_asr.exceptions import LanguageModelError
from robostar_asr.lm import EOS, KneserNeyLM
from robostar_asr.mix import mix, read_arpa

DOMAIN = ["my mother likes coffee", "my father likes tea", "where is the library"]
GENERIC = ["the bus is late", "where is the bus", "i like my coffee hot", "the tea is cold"]


@pytest.fixture
def models(tmp_path: Path):
    d = KneserNeyLM.fit(DOMAIN, order=3).write_arpa(tmp_path / "d.arpa")
    g = KneserNeyLM.fit(GENERIC, order=3).write_arpa(tmp_path / "g.arpa")
    return read_arpa(d), read_arpa(g)


def test_listed_ngrams_are_the_exact_mixture(models) -> None:
    dom, gen = models
    m = mix(dom, gen, 0.3)
    assert m.vocabulary == dom.vocabulary | gen.vocabulary  # open: both vocabularies
    for ng in [("coffee",), ("my", "mother"), ("where", "is", "the"), ("the", "bus", "is")]:
        want = 0.3 * 10 ** dom.log10_prob(ng) + 0.7 * 10 ** gen.log10_prob(ng)
        assert 10 ** m.log10_prob(ng) == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("weight", [0.1, 0.5, 0.9])
def test_every_context_sums_to_one(models, weight: float) -> None:
    m = mix(*models, weight)
    words = sorted(m.vocabulary - {"<s>"})
    contexts = [(), ("<s>",), ("my",), ("is", "the"), ("<s>", "where"), ("bus",), ("tea", "is")]
    for ctx in contexts:
        total = math.fsum(10 ** m.log10_prob((*ctx, w)) for w in words)
        assert total == pytest.approx(1.0, abs=1e-6), (ctx, total)


def test_written_file_is_read_by_pocketsphinx_with_the_same_probabilities(
    models, tmp_path: Path
) -> None:
    import pocketsphinx as ps

    m = mix(*models, 0.4)
    path = m.write(tmp_path / "mix.arpa")
    assert read_arpa(path).grams[1].keys() == m.grams[1].keys()
    logmath = ps.LogMath()
    lm = ps.NGramModel(ps.Config(loglevel="FATAL"), logmath, str(path))
    for ctx, w in [((), "tea"), (("my",), "mother"), (("the", "bus"), "is"), (("is",), EOS)]:
        theirs = logmath.exp(lm.prob([w, *reversed(ctx)]))  # pocketsphinx: newest first
        assert theirs == pytest.approx(10 ** m.log10_prob((*ctx, w)), rel=2e-3)


def test_bad_weight_and_bad_files(models, tmp_path: Path) -> None:
    with pytest.raises(LanguageModelError, match="weight"):
        mix(*models, 1.0)
    with pytest.raises(LanguageModelError, match="does not exist"):
        read_arpa(tmp_path / "none.arpa")
    (tmp_path / "x.arpa").write_text("hello\n")
    with pytest.raises(LanguageModelError, match="not an ARPA"):
        read_arpa(tmp_path / "x.arpa")


@pytest.mark.slow
def test_the_mixed_model_is_built_once_and_loaded_by_the_recogniser(tmp_path: Path) -> None:
    from robostar_asr.adapted import mixed_adapted_model
    from robostar_asr.domain import DomainText
    from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer

    generic = KneserNeyLM.fit(GENERIC, order=3).write_arpa(tmp_path / "generic.arpa")
    dom = DomainText(tuple(DOMAIN), ("zorblax",))
    a = mixed_adapted_model(dom, generic, weight=0.6, root=tmp_path / "cache")
    assert mixed_adapted_model(dom, generic, weight=0.6, root=tmp_path / "cache") == a
    assert mixed_adapted_model(dom, generic, weight=0.4, root=tmp_path / "cache") != a
    words = read_arpa(a.lm_path).vocabulary
    assert {"mother", "zorblax", "bus", "hot"} <= words  # both vocabularies
    prons = {ln.split()[0] for ln in a.dict_path.read_text().splitlines()}
    assert {"zorblax", "mother", "bus"} <= prons  # espeak-ng word from the domain + CMUdict
    rec = PocketsphinxRecognizer.adapted(a)
    assert rec.lm_path == a.lm_path
    with pytest.raises(LanguageModelError, match="does not exist"):
        mixed_adapted_model(dom, tmp_path / "none.arpa", root=tmp_path / "cache")
