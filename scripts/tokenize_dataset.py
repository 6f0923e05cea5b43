#!/usr/bin/env python
"""Turn a dataset into token files: every split -> OUT/{split}.npz with all scales and parts.

Example:
    python scripts/tokenize_dataset.py --tokenizer outputs/tok_fsq/best.pt --out outputs/tokens

The file layout is documented in ``robostar_generator.tokenizer.token_files``; read it back
with ``read_token_file``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robostar_data.datasets import SOURCES, DataSpec, arrays, load_motions
from robostar_generator.tokenizer.model import MotionTokenizer, sha256_file
from robostar_generator.tokenizer.pyramid import DEFAULT_DIVISORS
from robostar_generator.tokenizer.token_files import tokenize_motions, write_token_file


def _optional_path(value: str) -> Path | None:
    return Path(value) if value else None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--tokenizer", type=Path, required=True, help="MotionTokenizer checkpoint")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--source", choices=SOURCES, default="synthsign")
    p.add_argument("--root", type=Path, help="How2Sign root (how2sign) or snapshot .npz (npz)")
    p.add_argument("--seed-corpus", type=int, default=0)
    p.add_argument("--n-sentences", type=int)
    p.add_argument(
        "--cache-dir",
        type=_optional_path,
        default=Path("outputs/cache/synthsign"),
        help="SynthSign npz cache folder ('' = no cache)",
    )
    p.add_argument("--splits", nargs="+", default=["train", "val", "test"])
    p.add_argument("--divisors", type=int, nargs="+", default=list(DEFAULT_DIVISORS))
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--device", default="cpu")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    tok = MotionTokenizer.load(args.tokenizer, device=args.device)
    sha = sha256_file(args.tokenizer)
    spec = DataSpec(args.source, args.root, args.seed_corpus, args.n_sentences, args.cache_dir)
    summary = {"tokenizer": str(args.tokenizer), "sha256": sha, "splits": {}}
    for split in args.splits:
        motions = load_motions(spec, split, fps=tok.config.fps, progress=True)
        scales = tokenize_motions(
            tok, arrays(motions), divisors=args.divisors, batch_size=args.batch_size, progress=True
        )
        path = write_token_file(
            args.out / f"{split}.npz",
            scales,
            divisors=args.divisors,
            names=[m.name for m in motions],
            texts=[m.text for m in motions],
            frames=[m.data.shape[0] for m in motions],
            fps=tok.config.fps,
            vocab_sizes=tok.vocab_sizes,
            tokenizer_sha256=sha,
        )
        summary["splits"][split] = {"file": str(path), "sequences": len(scales)}
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
