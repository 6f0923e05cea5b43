"""Decode with both language models, keep the transcript expected to have fewer errors.

The adapted (domain) LM is far better on sentences of its domain and far worse outside it;
the generic LM the other way round. ``ChoosingRecognizer`` runs both pocketsphinx decoders on
every utterance (streaming feeds both while the speaker talks, so the end of speech costs two
final passes) and chooses per utterance with a calibrated logistic model of "the generic
transcript has fewer word errors than the adapted one" (``ChoiceModel``) over three features
that need no reference text (``choice_features``):

- ``adapted_confidence``, ``generic_confidence``: mean word posterior of each transcript;
- ``acoustic_gain``: the generic path's acoustic log-score per 10 ms frame minus the adapted
  path's (how much acoustic fit the domain LM gave up to say domain words).

The weights are fitted (``fit_choice_model``: logistic regression weighted by the difference
in word errors, so the fit minimises expected errors, not mistaken choices) on validation
utterances only and shipped as ``choice_model.json`` with how they were made
(``scripts/calibrate_asr_choice.py`` rebuilds it). Each chosen transcript says why
(``Transcript.explanation``: both texts' confidences, the probability and the winner); the
node puts it in the log and the FINISHED event.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from robostar_asr.exceptions import CheckpointError
from robostar_asr.recognizer import (
    Recognizer,
    StreamingRecognizer,
    Timing,
    Transcript,
    check_audio,
)

__all__ = [
    "FEATURES",
    "ChoiceModel",
    "ChoosingRecognizer",
    "choice_features",
    "fit_choice_model",
]

FEATURES = ("adapted_confidence", "generic_confidence", "acoustic_gain")
_DEFAULT_FILE = "choice_model.json"


def choice_features(adapted: Transcript, generic: Transcript) -> dict[str, float]:
    """The chooser's inputs for one utterance decoded by both recognisers.

    An empty transcript has confidence 0; a missing acoustic score gives a gain of 0.
    """

    def conf(t: Transcript) -> float:
        return float(t.confidence) if t.text and t.confidence is not None else 0.0

    gain = 0.0
    if adapted.acoustic_score is not None and generic.acoustic_score is not None:
        gain = float(generic.acoustic_score - adapted.acoustic_score)
    return {
        "adapted_confidence": conf(adapted),
        "generic_confidence": conf(generic),
        "acoustic_gain": gain,
    }


@dataclass(frozen=True)
class ChoiceModel:
    """Logistic model: P(generic better) = sigmoid(w . (x - mean) / scale + bias).

    Args:
        weights, mean, scale: per feature, in the order of ``features``.
        bias: intercept; the generic transcript is chosen when the probability exceeds 0.5.
        provenance: how the weights were made (data, sizes, command, date).
    """

    weights: tuple[float, ...]
    mean: tuple[float, ...]
    scale: tuple[float, ...]
    bias: float
    features: tuple[str, ...] = FEATURES
    provenance: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.features)
        if not (len(self.weights) == len(self.mean) == len(self.scale) == n):
            raise CheckpointError(f"choice model: {n} features but weights/mean/scale differ")
        if unknown := set(self.features) - set(FEATURES):
            raise CheckpointError(f"choice model: unknown features {sorted(unknown)}")
        if not all(math.isfinite(v) for v in (*self.weights, *self.mean, self.bias)) or not all(
            s > 0 and math.isfinite(s) for s in self.scale
        ):
            raise CheckpointError("choice model: weights must be finite and scales positive")

    def p_generic(self, features: Mapping[str, float]) -> float:
        """Probability that the generic transcript has fewer word errors."""
        z = self.bias + sum(
            w * (features[k] - m) / s
            for k, w, m, s in zip(self.features, self.weights, self.mean, self.scale, strict=True)
        )
        return 1.0 / (1.0 + math.exp(-max(min(z, 50.0), -50.0)))

    # --- files --------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        return {
            "features": list(self.features),
            "weights": list(self.weights),
            "mean": list(self.mean),
            "scale": list(self.scale),
            "bias": self.bias,
            "provenance": dict(self.provenance),
        }

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_json(), indent=1) + "\n", encoding="utf-8")
        return path

    @classmethod
    def load(cls, path: str | Path) -> ChoiceModel:
        try:
            d = json.loads(Path(path).read_text(encoding="utf-8"))
            return cls(
                weights=tuple(float(v) for v in d["weights"]),
                mean=tuple(float(v) for v in d["mean"]),
                scale=tuple(float(v) for v in d["scale"]),
                bias=float(d["bias"]),
                features=tuple(d["features"]),
                provenance=d.get("provenance", {}),
            )
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise CheckpointError(f"cannot read choice model {str(path)!r}: {exc}") from None

    @classmethod
    def default(cls) -> ChoiceModel:
        """The shipped model (``robostar_asr/choice_model.json``), fitted for the wheel's
        en-us acoustic model."""
        with resources.as_file(resources.files("robostar_asr") / _DEFAULT_FILE) as p:
            return cls.load(p)

    @classmethod
    def for_acoustic_model(cls, hmm: str | Path | None) -> ChoiceModel:
        """The chooser fitted for an acoustic model: ``<hmm>/choice_model.json`` where the
        model directory has one (an adapted model can carry its own), else ``default()``."""
        if hmm and (Path(hmm) / _DEFAULT_FILE).is_file():
            return cls.load(Path(hmm) / _DEFAULT_FILE)
        return cls.default()

    @classmethod
    def resolve(cls, path: str | Path = "", hmm: str | Path | None = None) -> ChoiceModel:
        """The chooser a ``choice_model`` parameter names: that file, or ("") the one fitted
        for the acoustic model ``hmm`` (``for_acoustic_model``)."""
        return cls.load(path) if path else cls.for_acoustic_model(hmm or None)


def fit_choice_model(
    features: Sequence[Mapping[str, float]],
    adapted_errors: Sequence[float],
    generic_errors: Sequence[float],
    *,
    l2: float = 1e-2,
    provenance: Mapping[str, Any] | None = None,
) -> ChoiceModel:
    """Fit a ``ChoiceModel`` by Newton's method on a cost-weighted logistic loss.

    Label: the generic transcript had fewer word errors; weight: the difference in word
    errors (utterances where both are equally good carry a negligible 1e-3), so the fit
    minimises the expected number of word errors of the chosen transcripts. Features are
    standardised on the data; ``l2`` regularises the weights, 1e-6 the bias. Raises
    ``ValueError`` when no utterance favours one of the two (nothing to learn a choice from).
    """
    x = np.array([[f[k] for k in FEATURES] for f in features], dtype=float)
    ea, eg = np.asarray(adapted_errors, float), np.asarray(generic_errors, float)
    if x.shape[0] != ea.size or ea.size != eg.size or x.shape[0] == 0:
        raise ValueError("fit_choice_model: features and errors must be non-empty and aligned")
    mean, scale = x.mean(0), x.std(0)
    scale[scale < 1e-9] = 1.0
    z = np.c_[(x - mean) / scale, np.ones(len(x))]
    y = (eg < ea).astype(float)
    if not (eg < ea).any() or not (ea < eg).any():
        raise ValueError(
            "fit_choice_model: every utterance favours one model (or none): add speech on "
            "which each of the two is better"
        )
    w = np.abs(ea - eg) + 1e-3
    reg = np.diag([l2] * len(FEATURES) + [1e-6])
    beta = np.zeros(z.shape[1])
    for _ in range(100):
        p = 1.0 / (1.0 + np.exp(-np.clip(z @ beta, -50, 50)))
        grad = z.T @ (w * (p - y)) + reg @ beta
        hess = (z * (w * p * (1 - p))[:, None]).T @ z + reg
        step = np.linalg.solve(hess, grad)
        beta -= step
        if np.max(np.abs(step)) < 1e-10:
            break
    return ChoiceModel(
        weights=tuple(float(v) for v in beta[:-1]),
        mean=tuple(float(v) for v in mean),
        scale=tuple(float(v) for v in scale),
        bias=float(beta[-1]),
        provenance=dict(provenance or {}),
    )


class DecodingRecognizer(Recognizer, StreamingRecognizer, Protocol):
    """A recogniser both whole-utterance and streaming (``PocketsphinxRecognizer`` is one)."""


class ChoosingRecognizer:
    """``Recognizer`` + ``StreamingRecognizer`` over an adapted and a generic recogniser.

    Args:
        adapted: the domain-LM recogniser (``PocketsphinxRecognizer.adapted``).
        generic: the generic-LM recogniser (``PocketsphinxRecognizer.generic``).
        model: the chooser; None = the shipped ``ChoiceModel.default()``. Its weights are
            fitted for one acoustic model (``ChoiceModel.for_acoustic_model``).

    Both recognisers must report an acoustic score (pocketsphinx does). Not thread-safe.
    """

    def __init__(
        self,
        adapted: DecodingRecognizer,
        generic: DecodingRecognizer,
        model: ChoiceModel | None = None,
    ) -> None:
        self.adapted = adapted
        self.generic = generic
        self.model = model or ChoiceModel.default()
        self.n_generic = 0  # utterances where the generic transcript was chosen
        self.n_utterances = 0

    def _choose(self, a: Transcript, g: Transcript) -> Transcript:
        feats = choice_features(a, g)
        p = self.model.p_generic(feats)
        won, source = (g, "generic") if p > 0.5 else (a, "adapted")
        self.n_utterances += 1
        self.n_generic += source == "generic"
        timing = Timing(
            a.timing.audio_s,
            a.timing.decode_s + g.timing.decode_s,
            a.timing.finish_s + g.timing.finish_s,
        )
        why = (
            f"chose {source} (p_generic={p:.2f}; adapted {a.text!r} "
            f"conf={feats['adapted_confidence']:.2f}; generic {g.text!r} "
            f"conf={feats['generic_confidence']:.2f}; acoustic_gain={feats['acoustic_gain']:.2f})"
        )
        return dataclasses.replace(won, timing=timing, source=source, explanation=why)

    def transcribe(self, audio: np.ndarray) -> Transcript:
        x = check_audio(audio)
        return self._choose(self.adapted.transcribe(x), self.generic.transcribe(x))

    def start(self) -> None:
        self.adapted.start()
        self.generic.start()

    def feed(self, audio: np.ndarray) -> None:
        self.adapted.feed(audio)
        self.generic.feed(audio)

    def finish(self) -> Transcript:
        try:
            a = self.adapted.finish()
        finally:
            g = self.generic.finish()  # always finished: the decoder must leave its utterance
        return self._choose(a, g)
