"""The sign check on the embedded default's dictionary: a left-out sign is found and put in
where it belongs, never into what was published; streamed with the check, the first chunks
are those of the plain stream and the complete message extends them."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_generator.assets import default_generator
from robostar_generator.model import SignGenerator
from robostar_generator.sign_check import PARTS, SignCheck
from robostar_generator.token_stream import known_word_test, token_stream

WORDS = ("school", "fish", "chair")


@pytest.fixture(scope="module")
def generator() -> SignGenerator:
    return SignGenerator.load(default_generator())


@pytest.fixture(scope="module")
def check(generator) -> SignCheck:
    return SignCheck(generator.tokenizer, generator.retriever)


def _sentence(generator, keys: list[str]) -> dict[str, np.ndarray]:
    """Finest tokens: rest, the keys' prototype signs in order, rest."""
    [g] = generator.generate(["Fish."])
    rest = {p: g.scales[-1][p] for p in PARTS}
    protos = [generator.retriever.prototypes[k] for k in keys]
    return {
        p: np.concatenate([rest[p][:3], *[x[p] for x in protos], rest[p][-3:]]).astype(np.int64)
        for p in PARTS
    }


def test_signed_words_are_found_and_a_left_out_one_is_not(generator, check) -> None:
    keys = check.words("The school, fish and chair.")
    assert keys[:1] == ["SCHOOL"] and "FISH" in keys and "CHAIR" in keys
    keys = ["SCHOOL", "FISH", "CHAIR"]
    whole = check.find(check.decode(_sentence(generator, keys)), "school fish chair")
    assert [m.key for m in whole] == keys and all(m.signed for m in whole), whole
    assert whole[0].end < whole[1].end < whole[2].end  # found in the order they were signed
    gap = check.find(check.decode(_sentence(generator, ["SCHOOL", "CHAIR"])), "school fish chair")
    assert {m.key: m.signed for m in gap} == {"SCHOOL": True, "FISH": False, "CHAIR": True}


def test_the_missing_sign_goes_between_its_neighbours_and_is_then_found(generator, check) -> None:
    finest = _sentence(generator, ["SCHOOL", "CHAIR"])
    amended, inserts = check.amend(finest, "school fish chair")
    assert [i.key for i in inserts] == ["FISH"]
    fish = generator.retriever.prototypes["FISH"]
    at, n = inserts[0].token, inserts[0].tokens
    assert n == len(fish["body"]) and len(amended["body"]) == len(finest["body"]) + n
    school_end = 3 + len(generator.retriever.prototypes["SCHOOL"]["body"])
    assert abs(at - school_end) <= 2  # after SCHOOL, before CHAIR
    for p in PARTS:
        np.testing.assert_array_equal(amended[p][at : at + n], fish[p])
        np.testing.assert_array_equal(amended[p][:at], finest[p][:at])
        np.testing.assert_array_equal(amended[p][at + n :], finest[p][at:])
    again = check.find(check.decode(amended), "school fish chair")
    assert all(m.signed for m in again), again
    assert check.amend(amended, "school fish chair")[1] == []  # nothing left to put in


def test_nothing_goes_before_the_published_tokens_or_into_the_closing_rest(
    generator, check
) -> None:
    finest = _sentence(generator, ["SCHOOL", "CHAIR"])
    L = len(finest["body"])
    late, [ins] = check.amend(finest, "school fish chair", earliest=L - 4)
    assert ins.token == L - 4  # after SCHOOL, but not before what was published
    _, [last] = check.amend(finest, "school chair fish")  # after CHAIR: at the closing rest
    assert L - 4 <= last.token <= L - check.rest_tokens
    for p in PARTS:
        np.testing.assert_array_equal(late[p][: L - 4], finest[p][: L - 4])
    scales = check.pyramid(late, (8, 4, 2, 1))
    assert [len(s["body"]) for s in scales] == [
        int(np.ceil(len(late["body"]) / d)) for d in (8, 4, 2, 1)
    ]
    np.testing.assert_array_equal(scales[-1]["body"], late["body"])


def test_streaming_with_the_check_keeps_the_first_chunks_and_extends_them(generator, check) -> None:
    text = "Fish son bread chair cookie."  # the default leaves SON out (by the check)
    plain = list(token_stream(generator, text, known=known_word_test(generator)))
    seen: list = []
    checked = list(
        token_stream(generator, text, known=known_word_test(generator), check=check,
                     on_check=seen.append)
    )  # fmt: skip
    assert len(seen) == 1 and seen[0]  # it ran once, on the complete pyramid, and put signs in
    *early, last = checked
    assert last.complete and all(not c.complete for c in early)
    assert all(c.finest_available <= check.hold_tokens for c in early)
    for a, b in zip(early, plain, strict=False):  # the same first chunks, as early
        assert a.finest_available == b.finest_available
        for p in PARTS:
            np.testing.assert_array_equal(a.finest()[p], b.finest()[p])
    published = early[-1].finest_available
    L0 = plain[-1].finest_length
    assert last.finest_length == L0 + sum(i.tokens for i in seen[0])
    for p in PARTS:  # the published tokens are a prefix of the complete message
        np.testing.assert_array_equal(last.finest()[p][:published], early[-1].finest()[p])
    assert all(i.token >= published for i in seen[0])
