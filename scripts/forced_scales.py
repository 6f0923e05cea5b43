#!/usr/bin/env python
"""Which scale limits the generator: decode with the coarsest k scales teacher-forced.

For k = 0 .. M - 1 the first k scales of each sentence's ground-truth token pyramid (the
tokenizer's encoding of the reference motion, downsampled as in training) are given and the
remaining scales are decoded with the checkpoint's sampling; k = M is the tokenizer's own
reconstruction (every scale given). Every row uses the reference's length L_M, so the rows
differ only in which scales the model predicts. Prints one JSON object: per k, DTW-JPE body and
hand [m, divided by N + M], Dynamic Degree and Magnitude Ratio (``EvalSuite``).

If the row with every coarse scale forced (k = M - 1) is still far from the reconstruction, the
finest scale's prediction is the limit, not the coarse plan.

Example:
    python scripts/forced_scales.py --checkpoint src/robostar_generator/assets/default/generator \\
        --synth --split val --max-seqs 80 --drop-constant-dims
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import torch
from tqdm.auto import tqdm

from robostar_data.datasets import DataSpec, load_motions
from robostar_eval.suite import EvalSuite
from robostar_generator.model import SignGenerator
from robostar_generator.model.config import PARTS
from robostar_training import tokenize_motions

KEYS = ("jpe_body", "jpe_hand", "dynamic_degree", "magnitude_ratio")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--checkpoint", type=Path, required=True, help="SignGenerator directory")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--synth", action="store_true", help="SynthSign (embedded corpus)")
    src.add_argument("--how2sign", type=Path, metavar="ROOT", help="How2Sign SMPL-X root")
    p.add_argument("--split", default="val", help="split scored (default val: tune, not test)")
    p.add_argument("--stats-split", default="train", help="split of the dynamics statistics")
    p.add_argument("--data-seed", type=int, default=0, help="SynthSign seed")
    p.add_argument("--synth-cache", type=Path, default=Path("outputs/cache/synthsign"))
    p.add_argument("--max-seqs", type=int, default=80, help="first N sentences of the split")
    p.add_argument(
        "--drop-constant-dims", action="store_true",
        help="leave zero-variance dimensions out of the dynamics (as evaluate.py; SynthSign: on)",
    )  # fmt: skip
    p.add_argument("--batch", type=int, default=16, help="sentences per generate call")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    p.add_argument("--json", type=Path, help="also write the result here")
    return p


def load_split(args: argparse.Namespace, split: str) -> list:
    spec = DataSpec("synthsign" if args.synth else "how2sign", args.how2sign, args.data_seed,
                    cache_dir=args.synth_cache)  # fmt: skip
    return load_motions(spec, split, progress=True)


def ground_truth_pyramids(gen: SignGenerator, gt: list) -> list[list[dict]]:
    """The token pyramid of each reference (its tokenizer encoding, downsampled as in training)."""
    examples = tokenize_motions(gt, gen.tokenizer, gen.config.divisors,
                                max_tokens=gen.config.max_tokens, progress=False)  # fmt: skip
    by_name = {e.name: e for e in examples}
    return [by_name[m.name].scales for m in gt]


def forced_predictions(
    gen: SignGenerator, gt: list, k: int, batch: int, pyramids: list | None = None
) -> list:
    """Motions of ``gt``'s texts with the first ``k`` scales of their pyramids given
    (``pyramids``: :func:`ground_truth_pyramids`, computed here when not given)."""
    if pyramids is None:
        pyramids = ground_truth_pyramids(gen, gt)
    if k == len(gen.config.divisors):  # every scale given: the tokenizer's reconstruction
        return [gen.decode_motion(p[-1]).data for p in pyramids]
    out = []
    for s in tqdm(range(0, len(gt), batch), desc=f"k={k}", leave=False):
        chunk = pyramids[s : s + batch]
        lengths = [len(p[-1][PARTS[0]]) for p in chunk]
        prefix = []
        for m in range(k):
            width = max(len(p[m][PARTS[0]]) for p in chunk)
            scale = {part: torch.zeros(len(chunk), width, dtype=torch.long) for part in PARTS}
            for b, p in enumerate(chunk):
                for part in PARTS:
                    scale[part][b, : len(p[m][part])] = torch.as_tensor(p[m][part])
            prefix.append(scale)
        texts = [m.text for m in gt[s : s + batch]]
        out += [g.motion.data for g in gen.generate(texts, lengths=lengths, prefix=prefix)]
    return out


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    gen = SignGenerator.load(args.checkpoint)
    gt = load_split(args, args.split)[: args.max_seqs]
    if not gt:
        raise SystemExit(f"split {args.split!r} is empty")
    stats = [m.data for m in load_split(args, args.stats_split)]
    suite = EvalSuite(gt, stats_motions=stats, drop_constant_dims=args.drop_constant_dims)
    M = gen.config.num_scales
    rows = {}
    pyramids = ground_truth_pyramids(gen, gt)  # one encoding for every k
    for k in tqdm(range(M + 1), desc="forced scales"):
        row, _ = suite.score(forced_predictions(gen, gt, k, args.batch, pyramids))
        rows[str(k)] = {key: row[key] for key in KEYS}
    out = {
        "checkpoint": str(args.checkpoint),
        "split": args.split,
        "sentences": len(gt),
        "divisors": list(gen.config.divisors),
        "sampling": dataclasses.asdict(gen.sampling),
        "forced_scales": rows,
    }
    text = json.dumps(out, indent=1)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
