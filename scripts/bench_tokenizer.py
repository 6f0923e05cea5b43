#!/usr/bin/env python
"""Measure tokenizers on a dataset split and print one JSON object.

For each ``--tokenizer LABEL=PATH``: normalised MAE / RMSE (paper Table 4 columns; all 133
dims and per part, in the tokenizer's own normalisation), joint position errors after FK with
the built-in skeleton [mm] (12 metric body joints; 21 keypoints per hand in the body frame and
relative to the wrist), codebook utilisation and perplexity per part, bits per second and the
compression ratio vs float32 features, encode/decode throughput and the streaming lookahead.

Example:
    python scripts/bench_tokenizer.py --split val \\
        --tokenizer fsq=outputs/tok_fsq/best.pt --tokenizer vq=outputs/tok_vq/best.pt
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import torch

from robostar_core.motion import fk
from robostar_data.datasets import SOURCES, DataSpec, arrays, load_motions
from robostar_generator.tokenizer.metrics import evaluate_reconstruction, reconstruct
from robostar_generator.tokenizer.model import MotionTokenizer, sha256_file
from robostar_generator.tokenizer.streaming import StreamingDecoder


def _optional_path(value: str) -> Path | None:
    return Path(value) if value else None


def joint_errors_mm(gt: list[np.ndarray], rec: list[np.ndarray]) -> dict[str, float]:
    """Mean per-joint position errors [mm] after built-in FK (pelvis at the origin)."""
    skel = fk.BuiltinSkeleton()
    g = skel.forward(np.concatenate(gt))
    r = skel.forward(np.concatenate(rec))

    def mpjpe(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.linalg.norm(a - b, axis=-1).mean() * 1000.0)

    out = {"body_mpjpe_mm": mpjpe(g.metric_body(), r.metric_body())}
    for side in ("left", "right"):
        gh, rh = g.hand_keypoints(side), r.hand_keypoints(side)
        out[f"{side}_hand_mpjpe_mm"] = mpjpe(gh, rh)
        out[f"{side}_hand_wrist_rel_mpjpe_mm"] = mpjpe(gh - gh[:, :1], rh - rh[:, :1])
    return out


def bench_one(tok: MotionTokenizer, motions: list[np.ndarray], batch_size: int) -> dict:
    metrics = evaluate_reconstruction(tok, motions, batch_size=batch_size)
    t0 = time.perf_counter()
    recons, _ = reconstruct(tok, motions, batch_size=batch_size)
    seconds = time.perf_counter() - t0
    frames = sum(m.shape[0] for m in motions)
    metrics.update(joint_errors_mm(motions, recons))
    fps = tok.config.fps
    bits_per_token = sum(math.log2(k) for k in tok.vocab_sizes.values())
    metrics["bits_per_second"] = bits_per_token * fps / tok.factor
    metrics["compression_ratio_vs_float32"] = 133 * 32 * tok.factor / bits_per_token
    metrics["encode_decode_frames_per_second"] = frames / seconds
    stream = StreamingDecoder(tok)
    metrics["stream_lookahead_tokens"] = stream.lookahead
    metrics["stream_first_frame_latency_s"] = (stream.lookahead + 1) * tok.factor / fps
    metrics["parameters"] = sum(p.numel() for p in tok.parameters())
    return metrics


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--tokenizer", action="append", required=True, metavar="LABEL=PATH")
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
    p.add_argument("--split", default="val")
    p.add_argument("--limit", type=int, help="first N sequences only")
    p.add_argument("--batch-size", type=int, default=32)
    p.add_argument("--threads", type=int)
    args = p.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    spec = DataSpec(args.source, args.root, args.seed_corpus, args.n_sentences, args.cache_dir)
    result: dict = {"split": args.split, "source": args.source, "tokenizers": {}}
    for item in args.tokenizer:
        label, _, path = item.partition("=")
        tok = MotionTokenizer.load(path)
        motions = arrays(load_motions(spec, args.split, fps=tok.config.fps))[: args.limit]
        result["sequences"] = len(motions)
        result["frames"] = int(sum(m.shape[0] for m in motions))
        entry = bench_one(tok, motions, args.batch_size)
        entry["checkpoint"] = {"path": path, "sha256": sha256_file(path)}
        entry["config"] = tok.config.to_dict()
        result["tokenizers"][label] = entry
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
