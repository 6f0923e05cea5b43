"""Pronunciations: IPA -> CMU mapping, espeak-ng for words missing from CMUdict, text form."""

from __future__ import annotations

from pathlib import Path

import pytest

from robostar_asr.exceptions import PronunciationError
from robostar_asr.lexicon import (
    CMU_PHONES,
    build_dictionary,
    espeak_pronunciations,
    ipa_to_cmu,
    load_dictionary,
    write_dictionary,
)
from robostar_asr.text import normalize, words
from robostar_asr.tts import espeak_available

needs_espeak = pytest.mark.skipif(not espeak_available(), reason="espeak-ng/sox not installed")


@pytest.mark.parametrize(("ipa", "cmu"), [
    ("h_ə_l_ˈoʊ", "HH AH L OW"),
    ("tʃ_ˈɜː_tʃ", "CH ER CH"),
    ("dʒ_ˈʌ_dʒ", "JH AH JH"),
    ("θ_ˈɔː_t", "TH AO T"),
    ("b_ˈɔɪ", "B OY"),
    ("s_ˈaɪ_n_ɪ_ŋ", "S AY N IH NG"),
    ("w_ˈɛ_ð_ɚ", "W EH DH ER"),
])  # fmt: skip
def test_ipa_to_cmu_hand_cases(ipa: str, cmu: str) -> None:
    assert ipa_to_cmu(ipa) == tuple(cmu.split())


def test_ipa_to_cmu_rejects_unknown_and_empty() -> None:
    with pytest.raises(PronunciationError, match="'Q'"):
        ipa_to_cmu("h_Q")
    with pytest.raises(PronunciationError, match="no phones"):
        ipa_to_cmu("ˈ_ˌ")


def _edit(a: tuple[str, ...], b: tuple[str, ...]) -> int:
    d = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        prev, d[0] = d[0], i
        for j in range(1, len(b) + 1):
            prev, d[j] = d[j], min(d[j] + 1, d[j - 1] + 1, prev + (a[i - 1] != b[j - 1]))
    return d[-1]


@needs_espeak
def test_espeak_pronunciations_agree_with_cmudict() -> None:
    test = [
        "water",
        "coffee",
        "teacher",
        "morning",
        "tomorrow",
        "brother",
        "ticket",
        "house",
        "yesterday",
        "beautiful",
        "computer",
        "language",
        "thank",
        "station",
        "question",
    ]
    cmu = load_dictionary()
    got = espeak_pronunciations(test)
    errors = sum(min(_edit(got[w], v) for v in cmu[w]) for w in test)
    total = sum(len(cmu[w][0]) for w in test)
    assert errors / total < 0.2  # phone error rate of the espeak-ng -> CMU mapping
    assert all(set(p) <= CMU_PHONES for p in got.values())


@needs_espeak
def test_build_dictionary_fills_missing_words(tmp_path: Path) -> None:
    entries, generated = build_dictionary(["hello", "zorblax", "robostar"])
    assert generated == ["robostar", "zorblax"]
    assert entries["hello"] == load_dictionary()["hello"]
    assert entries["zorblax"][0][0] == "Z"
    path = tmp_path / "d.dict"
    entries["read"] = [("R", "IY", "D"), ("R", "EH", "D")]
    write_dictionary(path, entries)
    assert "read(2) R EH D" in path.read_text()
    assert load_dictionary(path) == entries


def test_normalize() -> None:
    assert normalize("Don't stop - it's 5 O'Clock!") == "don't stop it's 5 o'clock"
    assert normalize("  Café,  naïve  ") == "cafe naive"
    assert normalize("'quoted' words") == "quoted words"
    assert words("?!") == []
