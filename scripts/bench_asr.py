#!/usr/bin/env python3
"""ASR benchmark: WER and real-time factor, generic vs adapted LM, on espeak-ng speech.

Sentences: held-out SynthSign TEST sentences (the adapted LM is built from SynthSign TRAIN),
or text files given with --train/--test. Each test sentence is spoken by espeak-ng (16 kHz
mono via sox) and transcribed by pocketsphinx with the wheel's generic LM and with the
adapted LM (whole utterance and streamed in 0.1 s chunks). Prints one JSON object.

    .venv/bin/python scripts/bench_asr.py --n 50 [--train FILE --test FILE] [--latency]

--latency also streams a file of several utterances through the ASR node logic
(``StreamTranscriber``) in real time and reports end-of-speech -> text latency.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import jiwer
from tqdm import tqdm

from robostar_asr.adapted import (
    AdaptedModelConfig,
    build_adapted_model,
    corpus_sentences,
)
from robostar_asr.audio import load_audio
from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer
from robostar_asr.text import normalize
from robostar_asr.tts import espeak_wav


def _read_lines(path: Path) -> list[str]:
    return [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]


def evaluate(name: str, rec: PocketsphinxRecognizer, clips: list, refs: list[str], *,
             stream: bool) -> dict:  # fmt: skip
    hyps, decode_s, audio_s = [], 0.0, 0.0
    for audio in tqdm(clips, desc=name, leave=False):
        if stream:
            rec.start()
            for i in range(0, audio.size, 1600):
                rec.feed(audio[i : i + 1600])
            t = rec.finish()
        else:
            t = rec.transcribe(audio)
        hyps.append(t.text)
        decode_s += t.timing.decode_s
        audio_s += t.timing.audio_s
    wer = jiwer.wer([normalize(r) for r in refs], [h if h else "<empty>" for h in hyps])
    return {"wer": round(wer, 4), "rtf": round(decode_s / audio_s, 4), "examples": [
        {"ref": normalize(r), "hyp": h} for r, h in list(zip(refs, hyps, strict=True))[:3]
    ]}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--n", type=int, default=50, help="number of test sentences (default 50)")
    p.add_argument("--train", type=Path, help="training sentences file (default SynthSign train)")
    p.add_argument("--test", type=Path, help="test sentences file (default SynthSign test)")
    p.add_argument("--seed", type=int, default=0, help="SynthSign seed")
    p.add_argument("--open-weight", type=float, default=AdaptedModelConfig.open_weight)
    p.add_argument("--open-vocab", type=int, default=AdaptedModelConfig.open_vocab_size)
    p.add_argument("--no-stream", action="store_true", help="skip the streamed-decoding rows")
    p.add_argument("--latency", action="store_true", help="also measure node latency")
    p.add_argument("--workdir", type=Path, help="keep WAVs and the LM here (default: temp)")
    args = p.parse_args(argv)

    extra: list[str] = []
    if args.train:
        train = _read_lines(args.train)
    else:
        train, extra = corpus_sentences("train", seed=args.seed)
    test = _read_lines(args.test) if args.test else corpus_sentences("test", seed=args.seed)[0]
    train_set = {normalize(s) for s in train}
    held_out = [s for s in dict.fromkeys(test) if normalize(s) not in train_set]
    test = held_out[: args.n]
    if not test:
        print("no held-out test sentences", file=sys.stderr)
        return 1

    with tempfile.TemporaryDirectory() as tmp:
        work = args.workdir or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        cfg = AdaptedModelConfig(open_weight=args.open_weight, open_vocab_size=args.open_vocab)
        t0 = time.perf_counter()
        model = build_adapted_model(train, work / "lm", extra_words=extra, config=cfg)
        build_s = time.perf_counter() - t0
        clips = []
        for i, s in enumerate(tqdm(test, desc="espeak-ng", leave=False)):
            clips.append(load_audio(espeak_wav(s, work / f"test_{i:03d}.wav")))
        generic = PocketsphinxRecognizer.generic()
        adapted = PocketsphinxRecognizer.adapted(model)
        rows = {
            "generic": evaluate("generic", generic, clips, test, stream=False),
            "adapted": evaluate("adapted", adapted, clips, test, stream=False),
        }
        if not args.no_stream:
            rows["generic_streamed"] = evaluate("generic-s", generic, clips, test, stream=True)
            rows["adapted_streamed"] = evaluate("adapted-s", adapted, clips, test, stream=True)
        out = {
            "n_test": len(test),
            "n_train": len(train),
            "audio_s": round(float(sum(c.size for c in clips)) / 16000, 2),
            "lm_build_s": round(build_s, 2),
            "lm_bytes": model.lm_path.stat().st_size,
            "dict_bytes": model.dict_path.stat().st_size,
            "espeak_pronunciations": model.n_generated,
            "results": rows,
            "wer_ratio_adapted_over_generic": round(
                rows["adapted"]["wer"] / max(rows["generic"]["wer"], 1e-9), 4
            ),
        }
        if args.latency:
            from robostar_asr.stream import measure_latency

            out["latency"] = measure_latency(adapted, clips[:5], work=work)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
