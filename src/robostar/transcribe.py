"""Transcribe an audio file without ROS: endpoint it into utterances, print one per line.

    robostar transcribe speech.wav [--lm auto|adapted|generic|PATH.arpa --dict D]
    robostar transcribe speech.flac --whole        # one utterance, no VAD
    robostar transcribe speech.wav --backend granite --checkpoint DIR

Output lines: "<start_s>-<end_s>\t<text>" (or JSON lines with --json). Exit code 2 when the
file cannot be decoded.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tqdm import tqdm

from robostar_asr.audio import load_audio
from robostar_asr.backends import build_recognizer
from robostar_asr.endpoint import EndpointerConfig, segment
from robostar_asr.exceptions import AsrError, AudioDecodeError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("file", type=Path, help="WAV/FLAC/... file (any rate, any channels)")
    p.add_argument("--backend", choices=("pocketsphinx", "granite"), default="pocketsphinx")
    p.add_argument(
        "--lm",
        default="auto",
        help="auto (both LMs, the better transcript chosen per utterance) | adapted | generic "
        "| ARPA path",
    )
    p.add_argument("--dict", default="", help="pronunciation dictionary for an ARPA --lm")
    p.add_argument(
        "--domain",
        default="",
        help="domain text for --lm auto / adapted (default: SynthSign's, see robostar.domain)",
    )
    p.add_argument(
        "--hmm",
        default="",
        help="acoustic model directory ('espeak': adapted to espeak-ng's voice, see "
        "robostar adapt-asr; default: the wheel's en-us)",
    )
    p.add_argument("--checkpoint", default="", help="Granite Speech checkpoint directory")
    p.add_argument("--device", default="cpu", help="torch device for Granite")
    p.add_argument("--whole", action="store_true", help="transcribe the file as one utterance")
    p.add_argument("--hangover", type=float, default=EndpointerConfig.hangover_s,
                   help="silence that ends an utterance [s]")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON lines with timing")
    args = p.parse_args(argv)

    try:
        audio = load_audio(args.file)
        domain = args.domain
        if args.lm in ("auto", "adapted") and not domain:
            from robostar.domain import synthsign_domain_file

            domain = str(synthsign_domain_file())
        from robostar.adapt_asr import resolve_acoustic_model

        hmm = resolve_acoustic_model(args.hmm)
        rec = build_recognizer(args.backend, lm=args.lm, dict_path=args.dict, domain=domain,
                               checkpoint=args.checkpoint, device=args.device,
                               hmm=hmm)  # fmt: skip
        if args.whole:
            spans = [(0.0, audio.size / 16000, audio)]
        else:
            cfg = EndpointerConfig(hangover_s=args.hangover)
            spans = [(u.start_s, u.end_s, u.audio) for u in segment(audio, cfg)]
        for start, end, clip in tqdm(spans, desc="utterances", disable=len(spans) < 3):
            t = rec.transcribe(clip)
            if args.json:
                row = {"start_s": round(start, 3), "end_s": round(end, 3), "text": t.text,
                       "confidence": t.confidence, "rtf": round(t.timing.rtf, 4),
                       "model": t.source, "why": t.explanation}  # fmt: skip
                print(json.dumps(row))
            else:
                print(f"{start:.2f}-{end:.2f}\t{t.text}")
    except AudioDecodeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except AsrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
