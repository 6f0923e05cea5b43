"""Appendix A.2 retrieval rules: normalisation, lemma fallback, order, dedupe, first 3."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_generator.model import SignRetriever, TokenRangeError
from robostar_generator.model.config import PARTS
from robostar_generator.model.retrieval import lemma_candidates, resample_codes


def _protos(*words: str) -> dict[str, dict[str, np.ndarray]]:
    return {w: {p: np.arange(i, i + 5) for p in PARTS} for i, w in enumerate(words)}


def test_lemma_candidates() -> None:
    assert "STUDY" in lemma_candidates("STUDIES")
    assert "RUN" in lemma_candidates("RUNNING")
    assert "MAKE" in lemma_candidates("MAKING")
    assert "WALK" in lemma_candidates("WALKED")
    assert "HOUSE" in lemma_candidates("HOUSES")
    assert lemma_candidates("IS") == []  # too short to strip
    # irregular forms the suffix rules cannot reach, before any suffix candidate
    assert lemma_candidates("HAS")[0] == "HAVE" and lemma_candidates("HIM") == ["HE"]
    assert lemma_candidates("CHILDREN")[0] == "CHILD" and lemma_candidates("WENT") == ["GO"]


def test_exact_match_wins_over_lemma_and_order_dedupe_first_three() -> None:
    r = SignRetriever(_protos("WORK", "WORKS", "HOUSE", "BOOK", "CAT"))
    assert r.lookup("works") == "WORKS"  # exact form first
    assert r.lookup("working") == "WORK"  # fallback
    assert r.match("Cat book cat house book work") == ["CAT", "BOOK", "HOUSE"]
    assert r.match("nothing here matches") == []
    assert r.match("houses!") == ["HOUSE"]


def test_top_k_is_configurable() -> None:
    r = SignRetriever(_protos("A1", "B2", "C3"), top_k=2)
    assert r.match("c3 b2 a1") == ["C3", "B2"]


def test_prototypes_are_normalised_to_ten_tokens() -> None:
    np.testing.assert_array_equal(resample_codes(np.arange(5), 10), [0, 0, 1, 1, 2, 2, 3, 3, 4, 4])
    np.testing.assert_array_equal(resample_codes(np.arange(20), 10), np.arange(0, 20, 2))
    np.testing.assert_array_equal(resample_codes(np.array([7]), 10), [7] * 10)
    r = SignRetriever(_protos("HELLO"))
    assert all(len(r.prototypes["HELLO"][p]) == 10 for p in PARTS)
    with pytest.raises(TokenRangeError, match="non-empty"):
        resample_codes(np.array([], dtype=int), 10)


def test_serialised_prompt_holds_at_most_90_codes() -> None:
    r = SignRetriever(_protos("A1", "B2", "C3", "D4"))
    prompt = r.prompt("a1 b2 c3 d4")
    head, cues = prompt.split(" [SIGNS] ")
    assert head == "a1 b2 c3 d4"
    items = cues.split(" | ")
    assert [i.split()[0] for i in items] == ["A1", "B2", "C3"]
    codes = [t for i in items for t in i.split()[1:] if t not in ("B", "L", "R")]
    assert len(codes) == 90
    assert r.prompt("no match") == "no match"


def test_build_keeps_the_lowest_reconstruction_error_instance(tmp_path) -> None:
    dictionary = {"hello": [3.0, 1.0, 2.0], "empty": []}
    r = SignRetriever.build(
        dictionary,
        encode=lambda x: {p: np.full(4, int(x)) for p in PARTS},
        reconstruction_error=lambda x: x,
    )
    assert list(r.prototypes) == ["HELLO"]
    assert (r.prototypes["HELLO"]["body"] == 1).all()
    r.save(tmp_path / "r.json")
    again = SignRetriever.load(tmp_path / "r.json")
    assert again.match("hello") == ["HELLO"]
    np.testing.assert_array_equal(
        again.prototypes["HELLO"]["left_hand"], r.prototypes["HELLO"]["left_hand"]
    )


def test_bad_prototype_raises() -> None:
    with pytest.raises(TokenRangeError, match="lacks parts"):
        SignRetriever({"x": {"body": [1]}})


def test_build_from_motions_uses_the_tokenizer() -> None:
    from robostar_core.motion import Motion
    from robostar_generator.model.retrieval import build_from_motions

    from ._helpers import tiny_tokenizer

    tok = tiny_tokenizer()
    rng = np.random.default_rng(0)
    clips = [Motion(rng.normal(0, s, (16, 133)).astype(np.float32), 24.0) for s in (1.0, 0.01)]
    r = build_from_motions({"wave": clips}, tok)
    # the near-zero clip reconstructs better than the noisy one (an untrained decoder is smooth)
    tokens, _ = tok.encode(clips[1].data[None])
    expect = resample_codes(tokens["body"][0].numpy(), 10)
    np.testing.assert_array_equal(r.prototypes["WAVE"]["body"], expect)
