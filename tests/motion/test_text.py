"""One word key for the dictionary, the retrieval cues, the spelling plan and the baselines."""

from __future__ import annotations

import pytest

from robostar_core.text import normalize_word


@pytest.mark.parametrize(
    ("word", "key"),
    [
        ("don't,", "DONT"),
        ("Hello!", "HELLO"),
        ("Sign-Language", "SIGNLANGUAGE"),
        ("2024", "2024"),
        ("...", ""),
        ("Köln", "KLN"),  # non-ASCII letters are not [A-Z0-9]
        ("straße", "STRASSE"),  # upper-cased before anything is dropped
    ],
)
def test_a_word_is_keyed_upper_case_ascii_alphanumeric(word: str, key: str) -> None:
    assert normalize_word(word) == key
