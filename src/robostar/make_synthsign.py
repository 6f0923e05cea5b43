"""Generate the SynthSign corpus and write it in the How2Sign (SOKE) layout.

Writes, under ``--out``:

* ``{split}/poses/{NAME}/{NAME}_{i}_3D.pkl`` + ``{split}/re_aligned/...csv`` for the splits
  train, val, test, oov (read back with ``robostar_data.how2sign.load_split``);
* ``dictionary/{word}/{k}.npz``: the isolated-sign dictionary (with ``--dictionary``);
* ``synthsign_{seed}.npz``: all splits in one fast cache (with ``--npz``);
* ``corpus.json``: sentences, glosses, the lexicon with each word's sign parameters,
  held-out words/names, and corpus statistics.

Example: ``robostar make-synthsign --out outputs/synthsign --n-sentences 3000 --npz``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from robostar_data.dictionary import write_dictionary
from robostar_data.how2sign import write_split
from robostar_data.motion_file import write_motion_file
from robostar_data.synth import SPLITS, SynthSign


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--seed", type=int, default=0, help="corpus seed (default 0)")
    p.add_argument(
        "--n-sentences", type=int, default=3000, help="train+val+test sentences (default 3000)"
    )
    p.add_argument(
        "--n-oov", type=int, default=100, help="out-of-vocabulary sentences (default 100)"
    )
    p.add_argument(
        "--instances-per-word", type=int, default=4, help="dictionary clips per word (default 4)"
    )
    p.add_argument(
        "--dictionary", action="store_true", help="also write the isolated-sign dictionary"
    )
    p.add_argument(
        "--npz", action="store_true", help="also write a single-file npz cache of all splits"
    )
    p.add_argument("--no-how2sign", action="store_true", help="skip the per-frame pickle layout")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    corpus = SynthSign(
        args.seed,
        n_sentences=args.n_sentences,
        n_oov=args.n_oov,
        instances_per_word=args.instances_per_word,
    )
    motions = {s: corpus.split(s, progress=True) for s in SPLITS}
    t_render = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.no_how2sign:
        for s in SPLITS:
            write_split(args.out, s, motions[s], progress=True)
    if args.npz:
        write_motion_file(
            args.out / f"synthsign_{args.seed}.npz", [m for s in SPLITS for m in motions[s]]
        )
    if args.dictionary:
        write_dictionary(args.out / "dictionary", corpus.dictionary())
    stats = corpus.stats()
    stats["render_seconds"] = round(t_render, 1)
    meta = {
        "seed": args.seed,
        "fps": corpus.fps,
        "stats": stats,
        "oov_words": corpus.oov_words,
        "oov_names": corpus.oov_names,
        "splits": {
            s: [
                {"name": m.name, "text": m.text, "gloss": g}
                for m, g in zip(motions[s], corpus.glosses(s), strict=True)
            ]
            for s in SPLITS
        },
        "lexicon": {w: dataclasses.asdict(corpus.signs[w]) for w in corpus.lexicon},
    }
    (args.out / "corpus.json").write_text(json.dumps(meta, indent=1))
    json.dump(stats, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
