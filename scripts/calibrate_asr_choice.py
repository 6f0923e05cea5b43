"""Fit the ASR's adapted-vs-generic chooser (``robostar_asr.choice``) on validation speech.

Validation only: the first ``--n-val`` held-out SynthSign VAL sentences and the validation
half of the project's open-domain set (``robostar_asr/eval_sets/open_domain.txt``), spoken
by espeak-ng en-us at 130 words/min, streamed in 0.1 s chunks through fresh adapted and
generic pocketsphinx decoders per set (as the node decodes). The test halves are never read.
Writes the model JSON (default: the shipped file of that acoustic model, see --out) and
prints the validation WERs of adapted / generic / chosen / oracle as JSON.

    .venv/bin/python scripts/calibrate_asr_choice.py [--out FILE] [--n-val 60]
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
import tempfile
from pathlib import Path

import jiwer
import numpy as np
from tqdm import tqdm

from robostar.domain import synthsign_adapted_model
from robostar_asr.audio import load_audio
from robostar_asr.choice import choice_features, fit_choice_model
from robostar_asr.eval_sets import open_domain_set
from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer
from robostar_asr.recognizer import Transcript
from robostar_asr.text import normalize
from robostar_asr.tts import espeak_wav
from robostar_data.synth.lm_text import DEFAULT_AUGMENT_SEEDS, lm_sentences

SRC = Path(__file__).resolve().parents[1] / "src"
SHIPPED = SRC / "robostar_asr" / "choice_model.json"  # fitted for the wheel's acoustic model
SHIPPED_ESPEAK = SRC / "robostar" / "asr_choice_espeak.json"  # for robostar adapt-asr --espeak
WPM = 130
CHUNK = 1600  # 0.1 s at 16 kHz


def held_out(split: str, n: int) -> list[str]:
    """The first ``n`` sentences of a SynthSign split that the adapted LM never saw."""
    train, _ = lm_sentences("train", seed=0, augment_seeds=DEFAULT_AUGMENT_SEEDS)
    seen = {normalize(s) for s in train}
    return [s for s in dict.fromkeys(lm_sentences(split, seed=0)[0]) if normalize(s) not in seen][
        :n
    ]


def streamed(rec: PocketsphinxRecognizer, audio: np.ndarray) -> Transcript:
    rec.start()
    for i in range(0, audio.size, CHUNK):
        rec.feed(audio[i : i + CHUNK])
    return rec.finish()


def word_errors(ref: str, hyp: str) -> float:
    r = normalize(ref)
    return jiwer.process_words(r, hyp or "<empty>").wer * len(r.split())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument(
        "--out",
        type=Path,
        help="model JSON to write (default: the shipped file of the acoustic model: "
        "src/robostar_asr/choice_model.json for the wheel's, src/robostar/asr_choice_espeak.json "
        "for --hmm espeak, DIR/choice_model.json for --hmm DIR)",
    )
    p.add_argument("--n-val", type=int, default=60, help="SynthSign VAL sentences")
    p.add_argument("--l2", type=float, default=1e-2, help="weight regularisation")
    p.add_argument(
        "--hmm",
        default="",
        help="acoustic model directory ('espeak': robostar adapt-asr --espeak; default: the "
        "wheel's en-us); the chooser is fitted for that model",
    )
    args = p.parse_args(argv)

    from robostar.adapt_asr import resolve_acoustic_model

    hmm = resolve_acoustic_model(args.hmm, required=True)  # never fit one model for another
    shipped = SHIPPED_ESPEAK if args.hmm == "espeak" else SHIPPED
    out = args.out or (Path(hmm) / "choice_model.json" if hmm and args.hmm != "espeak" else shipped)
    am = {"hmm_path": hmm} if hmm else {}
    model = synthsign_adapted_model()
    sets = {
        "synthsign_val": held_out("val", args.n_val),
        "open_domain_val": open_domain_set()["val"],
    }
    feats, ea, eg, n_words, per_set = [], [], [], [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, sentences in sets.items():
            adapted, generic = (
                PocketsphinxRecognizer.adapted(model, **am),
                PocketsphinxRecognizer.generic(**am),
            )
            start = len(feats)
            for i, s in enumerate(tqdm(sentences, desc=name)):
                audio = load_audio(espeak_wav(s, Path(tmp) / f"{i}.wav", words_per_minute=WPM))
                a, g = streamed(adapted, audio), streamed(generic, audio)
                feats.append(choice_features(a, g))
                ea.append(word_errors(s, a.text))
                eg.append(word_errors(s, g.text))
                n_words.append(len(normalize(s).split()))
            per_set[name] = slice(start, len(feats))
    provenance = {
        "made_by": "scripts/calibrate_asr_choice.py",
        "date": dt.date.today().isoformat(),
        "data": {k: len(v) for k, v in sets.items()},
        "speech": f"espeak-ng en-us {WPM} words/min, streamed in 0.1 s chunks",
        "adapted_lm": str(model.lm_path.parent.name),
        "acoustic_model": Path(hmm).name if hmm else "en-us (wheel)",
        "l2": args.l2,
    }
    chooser = fit_choice_model(feats, ea, eg, l2=args.l2, provenance=provenance)
    ea_, eg_, nw = np.array(ea), np.array(eg), np.array(n_words)
    pick = np.array([chooser.p_generic(f) > 0.5 for f in feats])
    report = {}
    for name, sl in per_set.items():
        n = nw[sl].sum()
        report[name] = {
            "adapted_wer": round(ea_[sl].sum() / n, 4),
            "generic_wer": round(eg_[sl].sum() / n, 4),
            "chosen_wer": round(np.where(pick[sl], eg_[sl], ea_[sl]).sum() / n, 4),
            "oracle_wer": round(np.minimum(ea_[sl], eg_[sl]).sum() / n, 4),
            "chose_generic": int(pick[sl].sum()),
            "utterances": int(sl.stop - sl.start),
        }
    chooser = type(chooser)(
        **{**chooser.__dict__, "provenance": {**provenance, "validation": report}}
    )
    chooser.save(out)
    print(json.dumps({"out": str(out), "model": chooser.to_json()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
