"""Adapt the recogniser's acoustic model to a speaker: your recordings, or espeak-ng's voice.

pocketsphinx's en-us model was trained on human speech and loses phones of voices far from
it (``robostar_asr.acoustic`` says why and how the adaptation works). Two sources of speech:

    # your voice: a TSV of "audio file<TAB>transcript" lines (a few minutes of speech)
    robostar adapt-asr --recordings my_voice.tsv --out models/asr-me
    robostar launch --input speech -p asr.hmm=models/asr-me

    # espeak-ng's voice (what `robostar demo` and scripts/bench_asr.py speak with): SynthSign
    # TRAIN sentences only, so no validation or test sentence is ever adapted on
    robostar adapt-asr --espeak                       # prints the cached model directory

``espeak_speaker_model()`` builds the espeak-ng model once and caches it under
``$ROBOSTAR_CACHE_DIR/asr/`` (named after its recipe).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from robostar_asr.acoustic import METHODS, adapt_acoustic_model
from robostar_asr.adapted import cache_dir
from robostar_asr.exceptions import AsrError
from robostar_asr.lexicon import build_dictionary, write_dictionary
from robostar_asr.text import normalize

__all__ = [
    "ESPEAK_RATES",
    "espeak_speaker_model",
    "espeak_speaker_model_or_none",
    "main",
    "resolve_acoustic_model",
]

ESPEAK_RATES = (130, 160)  # words/min: the benchmark's rate and espeak-ng's (the demo's)
_FORMAT = 1
log = logging.getLogger(__name__)
_CHOOSER = "asr_choice_espeak.json"  # the chooser fitted for the default espeak-ng model


def _espeak_version() -> str:
    """espeak-ng's version number (the rest of its --version line names the install path)."""
    try:
        out = subprocess.run(["espeak-ng", "--version"], capture_output=True, text=True)
    except OSError:
        return "missing"
    m = re.search(r"\d+(\.\d+)+", out.stdout)
    return m.group(0) if m else out.stdout.strip()


def _dictionary_for(texts: Sequence[str], out: Path) -> Path:
    entries, _ = build_dictionary({w for t in texts for w in normalize(t).split()})
    write_dictionary(out, entries)
    return out


def espeak_speaker_model(
    *, n_sentences: int = 1000, method: str = "map", root: str | Path | None = None
) -> Path:
    """The acoustic model adapted to espeak-ng en-us, built on first use and cached.

    Speech: the first ``n_sentences`` distinct SynthSign(seed=0) TRAIN sentences, each
    spoken at one of ``ESPEAK_RATES`` in turn (``robostar_asr.tts.espeak_wav``). The
    directory also gets the chooser fitted for it (``choice_model.json``, see
    ``robostar_asr.choice``) when the shipped one was fitted for this recipe.
    """
    from robostar_data.synth import lm_text

    asr_dir = Path(root or cache_dir()) / "asr"
    key = hashlib.sha256(
        json.dumps(
            [
                _FORMAT,
                n_sentences,
                method,
                ESPEAK_RATES,
                _espeak_version(),
                lm_text.recipe_digest(seed=0, augment_seeds=(), memo_dir=asr_dir),
            ]
        ).encode()
    ).hexdigest()[:16]
    out = asr_dir / f"am-espeak-{key}"
    if not (out / "adaptation.json").is_file():
        _build_espeak_model(out, n_sentences=n_sentences, method=method)
    _install_chooser(out)
    return out


def espeak_speaker_model_or_none() -> Path | None:
    """``espeak_speaker_model()``, or None (with a warning) where the adaptation tools are
    missing: the caller then decodes with the wheel's acoustic model."""
    from robostar_asr.exceptions import BackendUnavailableError

    try:
        return espeak_speaker_model()
    except BackendUnavailableError as exc:
        log.warning("no espeak-ng acoustic model (%s): using the wheel's en-us model", exc)
        return None


def resolve_acoustic_model(name: str, *, required: bool = False) -> str:
    """A ``--hmm`` value -> the acoustic model directory for ``hmm_path`` ("" = the wheel's).

    "" or "en-us": the wheel's model; "espeak": ``espeak_speaker_model()`` (with
    ``required=False`` the wheel's model, with a warning, where the adaptation tools are
    missing); anything else: a model directory, returned as given.
    """
    if name in ("", "en-us"):
        return ""
    if name == "espeak":
        return str(espeak_speaker_model() if required else espeak_speaker_model_or_none() or "")
    return name


def _install_chooser(model_dir: Path) -> None:
    """Put the shipped chooser fitted for this very model (same recipe name) beside it; a
    model of another recipe keeps the default chooser (refit with
    ``scripts/calibrate_asr_choice.py --hmm espeak --out src/robostar/asr_choice_espeak.json``).
    """
    from importlib import resources

    from robostar_asr.choice import ChoiceModel

    with resources.as_file(resources.files("robostar") / _CHOOSER) as p:
        chooser = ChoiceModel.load(p)
    target = model_dir / "choice_model.json"
    if chooser.provenance.get("acoustic_model") != model_dir.name:
        log.warning(
            "the shipped chooser was fitted for %s, not %s: lm=auto uses the default chooser "
            "(refit: scripts/calibrate_asr_choice.py --hmm espeak)",
            chooser.provenance.get("acoustic_model"),
            model_dir.name,
        )
        target.unlink(missing_ok=True)
        return
    if not target.is_file() or ChoiceModel.load(target) != chooser:
        tmp = target.with_suffix(f".tmp{os.getpid()}")
        chooser.save(tmp)
        os.replace(tmp, target)  # a reader sees the old file or the new one, never half


def _build_espeak_model(out: Path, *, n_sentences: int, method: str) -> None:
    from robostar_asr.tts import espeak_wav
    from robostar_data.synth import lm_text

    sentences = list(dict.fromkeys(lm_text.lm_sentences("train", seed=0, augment_seeds=())[0]))
    sentences = sentences[:n_sentences]
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        utts = []
        for i, s in enumerate(tqdm(sentences, desc="espeak-ng adaptation speech", leave=False)):
            rate = ESPEAK_RATES[i % len(ESPEAK_RATES)]
            utts.append((espeak_wav(s, tmp / f"{i:04d}.wav", words_per_minute=rate), s))
        adapt_acoustic_model(
            utts,
            out,
            dictionary=_dictionary_for(sentences, tmp / "adapt.dict"),
            method=method,
            provenance={
                "speaker": "espeak-ng en-us (robostar_asr.tts.espeak_wav)",
                "words_per_minute": list(ESPEAK_RATES),
                "sentences": f"the first {len(sentences)} SynthSign(seed=0) TRAIN sentences",
                "espeak": _espeak_version(),
            },
        )


def _read_recordings(path: Path) -> list[tuple[Path, str]]:
    rows = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        audio, sep, text = line.partition("\t")
        if not sep or not text.strip():
            raise SystemExit(f"{path}:{n}: expected 'audio file<TAB>transcript'")
        p = Path(audio)
        rows.append((p if p.is_absolute() else path.parent / p, text.strip()))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--recordings", type=Path, help="TSV: audio file<TAB>transcript per line")
    src.add_argument("--espeak", action="store_true", help="espeak-ng's voice (cached)")
    ap.add_argument("--out", type=Path, help="model directory (--recordings; required)")
    ap.add_argument("--method", choices=METHODS, default="map", help="map (default) or mllr")
    ap.add_argument("--n-sentences", type=int, default=1000, help="--espeak: sentences")
    args = ap.parse_args(argv)
    try:
        if args.espeak:
            out = espeak_speaker_model(n_sentences=args.n_sentences, method=args.method)
        else:
            if args.out is None:
                ap.error("--recordings needs --out")
            utts = _read_recordings(args.recordings)
            with tempfile.TemporaryDirectory() as tmp:
                d = _dictionary_for([t for _, t in utts], Path(tmp) / "adapt.dict")
                out = adapt_acoustic_model(
                    utts,
                    args.out,
                    dictionary=d,
                    method=args.method,
                    provenance={"recordings": str(args.recordings.resolve())},
                )
    except AsrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
