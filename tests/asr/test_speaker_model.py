"""The acoustic model adapted to espeak-ng's voice (what the demo and the benchmark speak)."""

from __future__ import annotations

import json

import pytest

from robostar_asr.acoustic import missing_tools
from robostar_asr.choice import ChoiceModel


@pytest.mark.slow
@pytest.mark.skipif(bool(missing_tools()), reason="adaptation tools missing")
def test_espeak_model_is_built_once_from_train_sentences_and_carries_its_chooser() -> None:
    """In the shared cache (the demo test uses the same model); building is tested on small
    data in test_acoustic."""
    from robostar.adapt_asr import espeak_speaker_model

    out = espeak_speaker_model()
    info = json.loads((out / "adaptation.json").read_text())
    assert info["method"] == "map" and info["utterances"] == 1000
    assert "TRAIN" in info["sentences"] and info["words_per_minute"] == [130, 160]
    assert (out / "mixture_weights").is_file() and not (out / "sendump").exists()
    # the shipped chooser was fitted for this very recipe, so it comes with the model
    chooser = ChoiceModel.for_acoustic_model(out)
    assert chooser.provenance["acoustic_model"] == out.name
    assert chooser != ChoiceModel.default()
    stamp = (out / "adaptation.json").stat().st_mtime_ns
    assert espeak_speaker_model() == out  # cached: not rebuilt
    assert (out / "adaptation.json").stat().st_mtime_ns == stamp
