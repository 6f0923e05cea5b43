"""Build a recogniser by backend name (the node's and the CLI's parameters), without ROS."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from robostar_asr.exceptions import RecognizerError
from robostar_asr.recognizer import Recognizer

__all__ = ["BACKENDS", "build_recognizer"]


def _pocketsphinx(
    *,
    lm: str,
    dict_path: str,
    domain: str,
    generic_lm: str = "",
    lm_weight: float = 0.5,
    choice_model: str = "",
    hmm: str = "",
    **_: Any,
) -> Any:
    from robostar_asr.adapted import default_adapted_model, mixed_adapted_model
    from robostar_asr.choice import ChoiceModel, ChoosingRecognizer
    from robostar_asr.domain import DomainText
    from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer

    am = {"hmm_path": hmm} if hmm else {}
    if lm == "generic":
        return PocketsphinxRecognizer.generic(**am)
    if lm in ("auto", "adapted", "mixed"):
        if not domain:
            raise RecognizerError(
                f"lm {lm!r} needs a domain text file (parameter 'domain'; scripts/launch.py "
                "writes SynthSign's, `python -m robostar.domain` prints its path), or use "
                "lm 'generic' or an ARPA path"
            )
        text = DomainText.load(domain)
        if lm == "mixed":
            if not generic_lm:
                raise RecognizerError("lm 'mixed' needs a generic ARPA LM (parameter 'generic_lm')")
            model = mixed_adapted_model(text, generic_lm, weight=lm_weight)
        else:
            model = default_adapted_model(text)
        rec = PocketsphinxRecognizer.adapted(model, **am)
        if lm == "auto":
            choice = ChoiceModel.resolve(choice_model, hmm)
            return ChoosingRecognizer(rec, PocketsphinxRecognizer.generic(**am), choice)
        return rec
    return PocketsphinxRecognizer(lm_path=lm, dict_path=dict_path or None, **am)


def _granite(*, checkpoint: str, device: str, **_: Any) -> Any:
    from robostar_asr.granite import GraniteSpeechRecognizer

    return GraniteSpeechRecognizer.from_pretrained(checkpoint, device=device)


BACKENDS: dict[str, Callable[..., Any]] = {"pocketsphinx": _pocketsphinx, "granite": _granite}


def build_recognizer(
    backend: str,
    *,
    lm: str = "auto",
    dict_path: str = "",
    domain: str = "",
    generic_lm: str = "",
    lm_weight: float = 0.5,
    checkpoint: str = "",
    device: str = "cpu",
    choice_model: str = "",
    hmm: str = "",
) -> Recognizer:
    """A recogniser for ``backend`` ("pocketsphinx" or "granite").

    Args:
        lm: pocketsphinx LM: "auto" (both the adapted and the generic LM on every utterance,
            the better transcript chosen by ``choice.ChoiceModel``), "adapted" (built from
            ``domain``, cached; closed vocabulary), "mixed" (the same interpolated with
            ``generic_lm``), "generic", or an ARPA/bin path.
        dict_path: pronunciation dictionary to go with an LM path ("" = CMUdict).
        domain: domain text file (:class:`~robostar_asr.domain.DomainText`) for "adapted"
            and "mixed".
        generic_lm: for "mixed": a generic ARPA LM, interpolated with the domain's
            (``adapted.mixed_adapted_model``; ``lm_weight`` on the domain, in (0, 1)).
        checkpoint: Granite Speech checkpoint directory.
        device: torch device for Granite.
        choice_model: for "auto": a ``ChoiceModel`` JSON file ("" = the one fitted for the
            acoustic model: ``<hmm>/choice_model.json`` if it has one, else the shipped one).
        hmm: pocketsphinx acoustic model directory ("" = the wheel's en-us), e.g. one adapted
            to the speaker by ``acoustic.adapt_acoustic_model``.
    """
    try:
        make = BACKENDS[backend]
    except KeyError:
        raise RecognizerError(
            f"unknown ASR backend {backend!r}; valid: {', '.join(BACKENDS)}"
        ) from None
    return make(
        lm=lm,
        dict_path=dict_path,
        domain=domain,
        generic_lm=generic_lm,
        lm_weight=lm_weight,
        checkpoint=checkpoint,
        device=device,
        choice_model=choice_model,
        hmm=hmm,
    )
