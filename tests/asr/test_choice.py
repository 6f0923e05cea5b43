"""The adapted-vs-generic chooser: fitting, files, the choice itself, and on real decoders."""

from __future__ import annotations

import dataclasses
import json
import math
import random

import numpy as np
import pytest

from robostar_asr.audio import load_audio
from robostar_asr.backends import build_recognizer
from robostar_asr.choice import (
    FEATURES,
    ChoiceModel,
    ChoosingRecognizer,
    choice_features,
    fit_choice_model,
)
from robostar_asr.exceptions import CheckpointError
from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer
from robostar_asr.recognizer import Timing, Transcript
from robostar_asr.text import normalize
from robostar_asr.tts import espeak_wav


class _Fixed:
    """A recogniser that always says the same thing (counts its calls and fed samples)."""

    def __init__(self, text: str, confidence: float, acoustic: float) -> None:
        self.text, self.confidence, self.acoustic = text, confidence, acoustic
        self.calls, self.fed = 0, 0

    def _t(self) -> Transcript:
        self.calls += 1
        return Transcript(
            self.text, self.confidence, Timing(1.0, 0.1, 0.01), acoustic_score=self.acoustic
        )

    def transcribe(self, audio):
        return self._t()

    def start(self):
        pass

    def feed(self, audio):
        self.fed += audio.size

    def finish(self):
        return self._t()


# p_generic = sigmoid(10 * (generic_confidence - adapted_confidence)): the more confident wins
_BY_CONFIDENCE = ChoiceModel(weights=(-10.0, 10.0, 0.0), mean=(0, 0, 0), scale=(1, 1, 1), bias=0)


def test_the_transcript_expected_to_be_better_wins_and_says_why() -> None:
    audio = np.zeros(1600, np.float32)
    adapted, generic = _Fixed("my brother finds an apple", 0.9, -5.0), _Fixed("other", 0.3, -4.0)
    both = ChoosingRecognizer(adapted, generic, _BY_CONFIDENCE)
    t = both.transcribe(audio)
    assert (t.text, t.source) == ("my brother finds an apple", "adapted")
    assert adapted.calls == generic.calls == 1  # both decode every utterance
    assert "chose adapted" in t.explanation and "'other' conf=0.30" in t.explanation
    assert "acoustic_gain=1.00" in t.explanation
    assert math.isclose(t.timing.decode_s, 0.2) and math.isclose(t.timing.finish_s, 0.02)
    generic.confidence = 0.95
    both.start()
    both.feed(audio)
    assert adapted.fed == generic.fed == audio.size  # streaming drives both
    t = both.finish()
    assert (t.text, t.source) == ("other", "generic")
    assert (both.n_utterances, both.n_generic) == (2, 1)


def test_features_of_empty_and_scoreless_transcripts() -> None:
    a = Transcript("", 0.8, Timing(1, 0, 0), acoustic_score=-3.0)
    g = Transcript("words", None, Timing(1, 0, 0))
    f = choice_features(a, g)
    assert f == {"adapted_confidence": 0.0, "generic_confidence": 0.0, "acoustic_gain": 0.0}
    assert tuple(f) == FEATURES


def test_fit_learns_the_rule_behind_the_errors_and_ignores_ties() -> None:
    rng = random.Random(0)

    def sample(n: int):
        feats, ea, eg = [], [], []
        for _ in range(n):
            f = {k: rng.uniform(0, 1) for k in FEATURES}
            f["acoustic_gain"] = rng.gauss(0, 1)
            generic_better = f["acoustic_gain"] < -0.2  # the rule the errors follow
            ea.append(3.0 if generic_better else 0.0)
            eg.append(0.0 if generic_better else 3.0)
            feats.append(f)
        return feats, ea, eg

    feats, ea, eg = sample(300)
    model = fit_choice_model(feats, ea, eg)
    test_feats, test_ea, test_eg = sample(200)
    chosen = [model.p_generic(f) > 0.5 for f in test_feats]
    right = [c == (g < a) for c, a, g in zip(chosen, test_ea, test_eg, strict=True)]
    assert np.mean(right) > 0.95
    assert model.weights[FEATURES.index("acoustic_gain")] < 0  # lower gain -> generic
    # ties (equal errors) carry almost no weight: 300 of them, all at low gain (where the rule
    # says generic), move the probabilities by little; weighted like a one-error difference
    # towards adapted they would flip the choice there
    tie_feats = [{**f, "acoustic_gain": -abs(f["acoustic_gain"]) - 1} for f in feats]
    with_ties = fit_choice_model(feats + tie_feats, ea + [1.0] * 300, eg + [1.0] * 300)
    as_losses = fit_choice_model(feats + tie_feats, ea + [0.0] * 300, eg + [1.0] * 300)
    probe = [{**f, "acoustic_gain": -1.5} for f in test_feats]
    assert max(abs(with_ties.p_generic(f) - model.p_generic(f)) for f in probe) < 0.05
    assert np.mean([as_losses.p_generic(f) > 0.5 for f in probe]) < 0.5
    with pytest.raises(ValueError, match="favours one model"):
        fit_choice_model(feats, [0.0] * 300, [1.0] * 300)


def test_model_files_round_trip_and_bad_files_are_named(tmp_path) -> None:
    m = dataclasses.replace(_BY_CONFIDENCE, provenance={"made_by": "test"})
    back = ChoiceModel.load(m.save(tmp_path / "m.json"))
    assert back == m
    bad = m.to_json() | {"weights": [1.0, float("nan"), 0.0]}
    (tmp_path / "nan.json").write_text(json.dumps(bad))
    with pytest.raises(CheckpointError, match="finite"):
        ChoiceModel.load(tmp_path / "nan.json")
    (tmp_path / "unknown.json").write_text(json.dumps(m.to_json() | {"features": ["a", "b", "c"]}))
    with pytest.raises(CheckpointError, match="unknown features"):
        ChoiceModel.load(tmp_path / "unknown.json")
    (tmp_path / "short.json").write_text("{}")
    with pytest.raises(CheckpointError, match="cannot read"):
        ChoiceModel.load(tmp_path / "short.json")
    with pytest.raises(CheckpointError):
        ChoiceModel.load(tmp_path / "missing.json")


@pytest.mark.parametrize("which", ["wheel", "espeak"])
def test_shipped_choosers_prefer_the_model_the_evidence_favours(which: str) -> None:
    from importlib import resources

    if which == "wheel":
        m = ChoiceModel.default()
    else:
        with resources.as_file(resources.files("robostar") / "asr_choice_espeak.json") as p:
            m = ChoiceModel.load(p)
        assert m.provenance["acoustic_model"].startswith("am-espeak-")
    assert m.features == FEATURES
    assert set(m.provenance["data"]) == {"synthsign_val", "open_domain_val"}  # validation only
    # a sure domain transcript beside an unsure generic one stays; an unsure one beside a sure
    # generic transcript goes (equal acoustic scores: the gain's weight differs in sign
    # between the two acoustic models)
    sure = {"adapted_confidence": 0.95, "generic_confidence": 0.4, "acoustic_gain": 0.0}
    unsure = {"adapted_confidence": 0.2, "generic_confidence": 0.95, "acoustic_gain": 0.0}
    assert m.p_generic(sure) < 0.5 < m.p_generic(unsure)
    # and on its own validation data it did better than the worse of the two everywhere and
    # better than either alone over both sets together
    rows = m.provenance["validation"].values()
    assert all(r["chosen_wer"] < max(r["adapted_wer"], r["generic_wer"]) for r in rows)
    total = {k: sum(r[k] * r["utterances"] for r in rows) for k in
             ("chosen_wer", "adapted_wer", "generic_wer")}  # fmt: skip
    assert total["chosen_wer"] < min(total["adapted_wer"], total["generic_wer"])


# Everyday sentences far outside the tests' template domain (and SynthSign's), all from
# the held-out half of the project's open-domain set.
_OPEN = ["is there a parking lot near the hotel", "excuse me is this seat taken",
         "she plays tennis with her friends every sunday"]  # fmt: skip


@pytest.mark.slow
def test_on_real_decoders_domain_speech_keeps_the_domain_lm_and_open_speech_gets_generic(
    adapted_model, test_clips, speech_dir
) -> None:
    """The shipped chooser was fitted on SynthSign; here the domain is the tests' template
    domain, so this also checks that its features carry over to another domain LM."""
    both = ChoosingRecognizer(
        PocketsphinxRecognizer.adapted(adapted_model), PocketsphinxRecognizer.generic()
    )
    domain = [both.transcribe(a) for _, a in test_clips[:4]]
    assert sum(t.source == "adapted" for t in domain) >= 3
    open_clips = [load_audio(espeak_wav(s, speech_dir / f"open{i}.wav", words_per_minute=130))
                  for i, s in enumerate(_OPEN)]  # fmt: skip
    chosen = [both.transcribe(a) for a in open_clips]
    assert sum(t.source == "generic" for t in chosen) >= 2
    # the chosen transcript is one of the two, never a blend
    for t in chosen:
        assert "chose " + t.source in t.explanation and repr(t.text) in t.explanation
    assert chosen[0].text == normalize(_OPEN[0])  # the generic LM gets this one right


def test_build_recognizer_auto_is_the_default_and_each_model_can_be_forced(tmp_path) -> None:
    from robostar_asr.domain import DomainText

    domain = DomainText(("i want water", "you need coffee today"), ("water", "coffee"))
    path = domain.save(tmp_path / "domain.json")
    rec = build_recognizer("pocketsphinx", domain=str(path))
    assert isinstance(rec, ChoosingRecognizer)
    assert isinstance(build_recognizer("pocketsphinx", lm="adapted", domain=str(path)),
                      PocketsphinxRecognizer)  # fmt: skip
    assert isinstance(build_recognizer("pocketsphinx", lm="generic"), PocketsphinxRecognizer)
    custom = _BY_CONFIDENCE.save(tmp_path / "choice.json")
    rec = build_recognizer("pocketsphinx", domain=str(path), choice_model=str(custom))
    assert rec.model == _BY_CONFIDENCE
