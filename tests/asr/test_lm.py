"""Kneser-Ney LM: normalisation, a hand-computed case, ARPA read back by pocketsphinx."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from robostar_asr.adapted import AdaptedModelConfig, build_adapted_model, default_adapted_model
from robostar_asr.domain import DomainText
from robostar_asr.exceptions import DomainTextError, LanguageModelError
from robostar_asr.lexicon import load_dictionary
from robostar_asr.lm import EOS, KneserNeyLM, generic_unigrams, main

SENTS = ["the cat sat on the mat", "the dog sat on the log", "a cat saw a dog", "The cat ate!"]


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("open_weight", [0.0, 0.2])
def test_distribution_sums_to_one_in_every_context(order: int, open_weight: float) -> None:
    lm = KneserNeyLM.fit(
        SENTS,
        order=order,
        extra_words=["bird"],
        open_unigrams={"zebra": 3.0, "cat": 1.0},
        open_weight=open_weight,
    )
    vocab = sorted(lm.vocabulary | {EOS})
    contexts = [(), ("<s>",), ("the",), ("the", "cat"), ("sat", "on"), ("zzz", "the"),
                ("<s>", "the"), ("on", "the", "mat")]  # fmt: skip
    for ctx in contexts:
        assert math.isclose(sum(lm.prob(w, ctx) for w in vocab), 1.0, abs_tol=1e-9), ctx
    assert lm.prob("bird") > 0  # lexicon word without counts
    assert (lm.prob("zebra") > 0) == (open_weight > 0)
    assert lm.prob("unicorn") == 0.0


def test_hand_computed_unigram_case() -> None:
    # counts a:2 b:1 </s>:1 -> n1=2, n2=1, D = 2/(2+2) = 0.5; total 4; gamma = 0.5*3/4
    lm = KneserNeyLM.fit(["a a b"], order=1)
    assert lm.discounts == [0.5]
    uniform = 1 / 3  # {a, b} + </s>
    assert math.isclose(lm.prob("a"), 1.5 / 4 + 0.375 * uniform)
    assert math.isclose(lm.prob("b"), 0.5 / 4 + 0.375 * uniform)
    assert math.isclose(lm.prob(EOS), 0.5 / 4 + 0.375 * uniform)


def test_continuation_counts_at_lower_orders() -> None:
    # "francisco" is frequent but only after "san": KN gives it a small unigram probability
    sents = ["san francisco"] * 5 + ["the dog", "a dog", "my dog", "his dog", "san jose"]
    lm = KneserNeyLM.fit(sents, order=2)
    assert lm.prob("dog") > lm.prob("francisco")
    assert lm.prob("francisco", ["san"]) > lm.prob("jose", ["san"])


def test_higher_order_lowers_held_out_perplexity() -> None:
    train = [f"the {a} {v} the {o}" for a in ("cat", "dog", "bird") for v in ("sees", "likes")
             for o in ("ball", "house", "tree")]  # fmt: skip
    held = ["the dog sees the tree", "the bird likes the house"]
    extra = ["ball", "house", "tree"]
    ppl = [KneserNeyLM.fit(train[:-3], order=n, extra_words=extra).perplexity(held)
           for n in (1, 2, 3)]  # fmt: skip
    assert ppl[2] < ppl[1] < ppl[0]


def test_bad_input_raises_named_errors() -> None:
    with pytest.raises(LanguageModelError, match="non-empty"):
        KneserNeyLM.fit(["", "  !? "])
    with pytest.raises(LanguageModelError, match="order"):
        KneserNeyLM.fit(SENTS, order=0)
    with pytest.raises(LanguageModelError, match="open_weight"):
        KneserNeyLM.fit(SENTS, open_unigrams={"a": 1.0}, open_weight=1.0)
    with pytest.raises(LanguageModelError, match="open_unigrams"):
        KneserNeyLM.fit(SENTS, open_weight=0.1)
    with pytest.raises(LanguageModelError, match="empty"):
        KneserNeyLM.fit(SENTS).perplexity([])


def test_arpa_file_read_by_pocketsphinx_gives_the_same_probabilities(tmp_path: Path) -> None:
    import pocketsphinx as ps

    lm = KneserNeyLM.fit(SENTS, order=3, open_unigrams={"zebra": 1.0}, open_weight=0.1)
    path = lm.write_arpa(tmp_path / "t.arpa")
    logmath = ps.LogMath()
    ps_lm = ps.NGramModel(ps.Config(loglevel="FATAL"), logmath, str(path))
    cases = [("cat", ()), ("cat", ("the",)), ("sat", ("the", "cat")), ("zebra", ("the", "cat")),
             ("mat", ("on", "the")), ("dog", ("<s>", "a")), (EOS, ("the", "log"))]  # fmt: skip
    for w, ctx in cases:
        ours = lm.prob(w, ctx)
        theirs = logmath.exp(ps_lm.prob([w, *reversed(ctx)]))  # pocketsphinx: newest first
        assert math.isclose(ours, theirs, rel_tol=2e-3), (w, ctx, ours, theirs)


def test_generic_unigrams_are_the_wheel_lm_probabilities() -> None:
    words = ["the", "weather", "coffee", "zzqxv", "Upper", "x-ray"]
    uni = generic_unigrams(words, top_k=None)
    assert set(uni) == {"the", "weather", "coffee"}
    assert uni["the"] > uni["weather"] > 0
    assert 0.02 < uni["the"] < 0.08  # the most frequent English word: a few percent
    top = generic_unigrams(load_dictionary().keys(), top_k=50)
    assert len(top) == 50 and "the" in top


def test_adapted_model_files_and_cache(tmp_path: Path) -> None:
    sents = ["please sign hello to the zorblax", "the robot signs hello"]
    cfg = AdaptedModelConfig(open_weight=0.05, open_vocab_size=100)  # open: 100 generic words
    model = build_adapted_model(sents, tmp_path / "m", extra_words=["goodbye"], config=cfg)
    dict_words = {ln.split()[0].split("(")[0] for ln in model.dict_path.read_text().splitlines()}
    arpa = model.lm_path.read_text()
    uni = arpa.split("\\1-grams:")[1].split("\\2-grams:")[0]
    lm_words = {ln.split("\t")[1] for ln in uni.strip().splitlines()} - {"<s>", "</s>"}
    assert lm_words == dict_words  # every LM word has a pronunciation
    assert {"zorblax", "goodbye", "the"} <= lm_words
    assert len(lm_words) >= 100
    assert model.n_generated == 1  # zorblax via espeak-ng
    dom = DomainText(tuple(sents), ("goodbye",), {"corpus": "test"})
    a = default_adapted_model(dom, config=cfg, root=tmp_path / "cache")
    b = default_adapted_model(dom, config=cfg, root=tmp_path / "cache")
    assert a.lm_path == b.lm_path and a.lm_path.is_file()
    assert json.loads((a.lm_path.parent / "meta.json").read_text())["corpus"] == "test"
    more = DomainText((*sents, "more"), ("goodbye",))
    assert default_adapted_model(more, config=cfg, root=tmp_path / "cache").lm_path != a.lm_path
    fewer_words = DomainText(tuple(sents))
    c = default_adapted_model(fewer_words, config=cfg, root=tmp_path / "cache")
    assert c.lm_path != a.lm_path  # the key is the whole text: sentences and words
    (a.lm_path.parent / "meta.json").unlink()  # an interrupted build: rebuilt, not trusted
    d = default_adapted_model(dom, config=cfg, root=tmp_path / "cache")
    assert d.lm_path == a.lm_path and d.lm_path.is_file() and d.dict_path.is_file()


def test_domain_text_round_trip_and_bad_files(tmp_path: Path) -> None:
    dom = DomainText(("i want water", "we need bread"), ("apple",), {"corpus": "x"}, ("zoe",))
    assert DomainText.load(dom.save(tmp_path / "d.json")) == dom
    with pytest.raises(DomainTextError, match="does not exist"):
        DomainText.load(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(DomainTextError, match="cannot read"):
        DomainText.load(tmp_path / "bad.json")
    (tmp_path / "shape.json").write_text(json.dumps({"sentences": "one string"}))
    with pytest.raises(DomainTextError, match="not a domain text"):
        DomainText.load(tmp_path / "shape.json")
    with pytest.raises(DomainTextError, match="at least one"):
        DomainText(("", "  "))


def test_lm_cli_writes_the_model(tmp_path: Path) -> None:
    src = tmp_path / "s.txt"
    src.write_text("\n".join(SENTS) + "\n")
    assert main(["--sentences", str(src), "--out", str(tmp_path / "o"), "--open-weight", "0"]) == 0
    assert (tmp_path / "o" / "adapted.arpa").is_file()
    assert "ngram 3=" in (tmp_path / "o" / "adapted.arpa").read_text()


def test_synthsign_vocabulary_covers_held_out_sentences() -> None:
    from robostar_asr.text import words
    from robostar_data.synth.lm_text import lm_sentences

    train, vocab = lm_sentences("train")
    test, _ = lm_sentences("test")
    known = set(vocab) | {w for s in train for w in words(s)}
    missing = {w for s in test for w in words(s)} - known
    assert not missing
    lm = KneserNeyLM.fit(train, order=3, extra_words=vocab)
    assert math.isfinite(lm.perplexity(test))


@pytest.mark.slow
def test_synthsign_domain_file_is_cached_by_its_recipe(tmp_path: Path, monkeypatch) -> None:
    """The app's SynthSign domain file is written once; a cached start builds no domain."""
    from robostar import domain
    from robostar_data.synth import lm_text

    calls = []

    def small(**kwargs):
        calls.append(tuple(kwargs["augment_seeds"]))
        return DomainText(("the robot signs hello", "please sign hello"), ("goodbye",))

    monkeypatch.setattr(domain, "synthsign_domain", small)
    first = domain.synthsign_domain_file(tmp_path)
    assert calls == [lm_text.DEFAULT_AUGMENT_SEEDS]
    assert DomainText.load(first).words == ("goodbye",)

    def no_text(**kwargs):
        raise AssertionError("the cached domain file generated corpus text")

    monkeypatch.setattr(domain, "synthsign_domain", no_text)
    assert domain.synthsign_domain_file(tmp_path) == first
    monkeypatch.setattr(domain, "synthsign_domain", small)
    other = domain.synthsign_domain_file(tmp_path, augment_seeds=(1, 2))
    assert other != first and calls[-1] == (1, 2)
    model = domain.synthsign_adapted_model(AdaptedModelConfig(open_weight=0.0), root=tmp_path)
    assert "goodbye" in model.dict_path.read_text()


def test_the_adapted_lm_without_a_domain_is_a_clear_error() -> None:
    from robostar_asr.backends import build_recognizer
    from robostar_asr.exceptions import RecognizerError

    with pytest.raises(RecognizerError, match="domain text"):
        build_recognizer("pocketsphinx", lm="adapted", domain="")


def test_the_recipe_name_follows_the_text_not_the_code() -> None:
    """The cache name of SynthSign's LM text is a hash of the text itself: equal for equal
    text (whatever module produced it), different for other seeds."""
    import hashlib
    import json

    from robostar_data.synth import lm_text

    sentences, words = lm_text.lm_sentences("train", seed=0, augment_seeds=())
    want = hashlib.sha256(json.dumps([sentences, words], ensure_ascii=False).encode())
    assert lm_text.recipe_digest(seed=0, augment_seeds=()) == "synthsign-" + want.hexdigest()[:16]
    assert lm_text.recipe_digest(seed=1, augment_seeds=()) != lm_text.recipe_digest(
        seed=0, augment_seeds=()
    )


def test_the_recipe_name_is_remembered_for_unchanged_code(tmp_path: Path, monkeypatch) -> None:
    """With a memo directory the name is generated once; a second start reads it back."""
    from robostar_data.synth import lm_text

    first = lm_text.recipe_digest(seed=0, augment_seeds=(), memo_dir=tmp_path)
    assert first == lm_text.recipe_digest(seed=0, augment_seeds=())  # the same name

    def no_text(*a, **k):
        raise AssertionError("generated the text although its name was remembered")

    monkeypatch.setattr(lm_text, "lm_sentences", no_text)
    assert lm_text.recipe_digest(seed=0, augment_seeds=(), memo_dir=tmp_path) == first
    (next(tmp_path.glob("lm-text-name-*.txt"))).write_text("garbage\n")  # a damaged memo
    with pytest.raises(AssertionError, match="generated the text"):
        lm_text.recipe_digest(seed=0, augment_seeds=(), memo_dir=tmp_path)
