#!/usr/bin/env python
"""Tune a generator checkpoint's classifier-free guidance scale on validation and store it.

Each candidate scale w decodes the first ``--n`` validation sentences (greedy argmax,
predicted lengths) and is scored against their raw motions by DTW-JPE body + hand [m] (the
training's selection metric) with the text dependence beside it; the lowest sum wins. With
``--write`` the winner becomes the checkpoint's default sampling (``"sampling"`` in
``generator.json``, used by the node, the CLI and ``scripts/evaluate.py``) and the whole table
is recorded under ``provenance.sampling_search``. Tune on validation, never on test.

A checkpoint trained without prompt dropout (``--uncond-prob 0``) has never seen the empty
prompt: guidance is meaningless for it and the script refuses.

Example:
    python scripts/tune_sampling.py outputs/gen/best --guidance 1 1.5 2 3 --write
    python scripts/tune_sampling.py outputs/gen/best --how2sign /data/how2sign --n 100
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import torch

from robostar_generator.model import Sampling, SignGenerator
from robostar_training import tune_guidance


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("checkpoint", type=Path, help="generator checkpoint directory")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--synth", action="store_true", default=True, help="SynthSign (default)")
    src.add_argument("--how2sign", type=Path, metavar="ROOT", help="How2Sign SMPL-X root")
    p.add_argument("--split", default="val", help="split to tune on (default val)")
    p.add_argument("--data-seed", type=int, default=0, help="SynthSign seed")
    p.add_argument("--synth-cache", type=Path, default=Path("outputs/cache/synthsign"))
    p.add_argument(
        "--corpus-sentences", type=int, default=3000,
        help="SynthSign size (default 3000, the corpus every model here is trained on)",
    )  # fmt: skip
    p.add_argument("--n", type=int, default=40, help="validation sentences (default 40)")
    p.add_argument(
        "--guidance", type=float, nargs="+", default=[1.0, 1.5, 2.0, 3.0],
        help="candidate scales (1 = off; default 1 1.5 2 3)",
    )  # fmt: skip
    p.add_argument("--write", action="store_true", help="store the best in generator.json")
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.split == "test":
        print("refusing to tune on the test split", file=sys.stderr)
        return 2
    meta_file = args.checkpoint / "generator.json"
    gen = SignGenerator.load(args.checkpoint, device=args.device)
    if gen.objective.uncond_prob <= 0 and any(w != 1.0 for w in args.guidance):
        print("this checkpoint was trained without prompt dropout: no guidance", file=sys.stderr)
        return 2
    fingerprint = None
    if args.how2sign is not None:
        from robostar_data import how2sign

        motions = how2sign.load_split(args.how2sign, args.split, on_error="skip")
    else:
        from robostar_data.synth import SynthSign

        corpus = SynthSign.cached(
            args.synth_cache, args.data_seed, progress=True, n_sentences=args.corpus_sentences
        )
        motions, fingerprint = corpus.split(args.split), corpus.fingerprint()
    motions = motions[: args.n]
    if not motions:
        print(f"the {args.split!r} split is empty", file=sys.stderr)
        return 2
    search = tune_guidance(
        gen, [m.text for m in motions], [m.data for m in motions], args.guidance, progress=True
    )
    report = {"split": args.split, "n": len(motions), "rows": search.rows, "best": search.best}
    if fingerprint is not None:
        report["data_fingerprint"] = fingerprint
    if args.write:
        meta = json.loads(meta_file.read_text())
        meta["sampling"] = dataclasses.asdict(
            dataclasses.replace(gen.sampling, guidance=search.best)
        )
        Sampling(**meta["sampling"])  # validated before it is written
        meta.setdefault("provenance", {})["sampling_search"] = report
        meta_file.write_text(json.dumps(meta, indent=1))
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
