"""restore(): the transcript reads as a sentence; what was recognised is kept word for word."""

from __future__ import annotations

import pytest

from robostar_asr.punctuate import restore
from robostar_asr.text import normalize

NAMES = ["zoe", "carlos", "Anna"]


@pytest.mark.parametrize(
    ("heard", "published"),
    [
        ("my name is zoe", "My name is Zoe."),
        ("where is the library", "Where is the library?"),
        ("why is the father cool", "Why is the father cool?"),
        ("do you like coffee", "Do you like coffee?"),
        ("i think i'm late and carlos knows", "I think I'm late and Carlos knows."),
        ("anna and i went home", "Anna and I went home."),
        ("thank you", "Thank you."),
        ("the idea is good", "The idea is good."),  # "i" only as a word, not inside one
    ],
)
def test_casing_and_final_punctuation(heard: str, published: str) -> None:
    assert restore(heard, names=NAMES) == published


def test_text_that_has_casing_or_punctuation_is_kept() -> None:
    assert restore("Nice to meet you, Zoe!", names=NAMES) == "Nice to meet you, Zoe!"
    assert restore("ok then.", names=NAMES) == "Ok then."
    assert restore("  ") == "" and restore("") == ""


@pytest.mark.parametrize("heard", ["my name is zoe", "where is the library", "i'm here"])
def test_restoring_never_changes_the_words(heard: str) -> None:
    assert normalize(restore(heard, names=NAMES)) == normalize(heard)
