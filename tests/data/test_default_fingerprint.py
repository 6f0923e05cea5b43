"""The embedded default was trained on exactly the corpus the code renders today."""

from __future__ import annotations

import json

import pytest

from robostar_data.synth import SynthSign
from robostar_data.synth import render as render_module
from robostar_generator.assets import DEFAULT_DIR, DataDriftError, check_data, verify


@pytest.fixture(scope="module")
def manifest() -> dict:
    return verify(DEFAULT_DIR)


def test_embedded_default_matches_todays_corpus(manifest: dict) -> None:
    today = SynthSign(0).fingerprint()
    check_data(manifest, today)  # raises DataDriftError after any change to the corpus code
    meta = json.loads((DEFAULT_DIR / "generator" / "generator.json").read_text())
    assert meta["provenance"]["data_fingerprint"] == today
    assert {"generator", "tokenizer", "backtranslator"} <= set(manifest["data"]["recorded_by"])
    for seed, fp in manifest["data"]["augmentation"].items():  # the extra training corpora too
        assert SynthSign(int(seed.removeprefix("synthsign"))).fingerprint() == fp


def test_a_changed_corpus_fails_the_check(manifest: dict, monkeypatch) -> None:
    original = render_module.min_jerk
    monkeypatch.setattr(render_module, "min_jerk", lambda u: original(u) ** 1.2)
    with pytest.raises(DataDriftError, match="retrain them"):
        check_data(manifest, SynthSign(0).fingerprint())
