#!/usr/bin/env python
"""Benchmark generator inference on this machine and print JSON.

For the model (a checkpoint, or the embedded default architecture freshly initialised: the
compute does not depend on the weights) and the same architecture with divisors (1,), at
several finest-scale lengths L_M (fixed through the user-length override):

- decoder steps per sentence (sum of the scale lengths);
- wall and CPU time per sentence [s] with the KV cache on and off (CPU time, one thread,
  is the number to compare on a shared machine; wall time includes waiting for the CPU);
- seconds of motion generated per second of compute (4 L_M frames at the model's fps);
- time to the first *final* streamed motion frame [s] (generate_stream + the tokenizer's
  StreamingDecoder: the conv decoder needs its lookahead of tokens before a frame is final);
- peak resident memory of the process [MiB] (ru_maxrss, after each configuration).

Example:
    python scripts/bench_generator.py --lengths 10 25 50 --repeats 2 > bench.json
    python scripts/bench_generator.py --checkpoint outputs/gen/best --batch 4
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from robostar_generator.model import BackboneConfig, GeneratorConfig, SignGenerator

SENTENCE = "my friend and i will meet at the library tomorrow morning"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--checkpoint", type=Path, help="SignGenerator directory (default: fresh)")
    p.add_argument("--tokenizer", type=Path, help="MotionTokenizer checkpoint for a fresh model")
    p.add_argument("--backbone", choices=("minilm", "scratch"), default="minilm")
    p.add_argument("--lengths", type=int, nargs="+", default=[10, 25, 50, 100])
    p.add_argument("--repeats", type=int, default=3, help="timed runs per point (median)")
    p.add_argument("--batch", type=int, default=1, help="sentences per generate call")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    p.add_argument("--no-uncached", action="store_true", help="skip the KV-cache-off timings")
    p.add_argument("--text", default=SENTENCE)
    return p


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def fresh(divisors, backbone: str, tokenizer_path: Path | None) -> SignGenerator:
    from robostar_generator.tokenizer.config import TokenizerConfig
    from robostar_generator.tokenizer.model import MotionTokenizer

    if tokenizer_path is not None:
        tok = MotionTokenizer.load(tokenizer_path)
    else:
        tok = MotionTokenizer(TokenizerConfig()).eval()
    cfg = GeneratorConfig(divisors=divisors, backbone=BackboneConfig(kind=backbone))
    torch.manual_seed(0)
    return SignGenerator.build(cfg, tok)


def with_divisors(gen: SignGenerator, divisors) -> SignGenerator:
    cfg = GeneratorConfig(**{**gen.config.to_dict(), "divisors": list(divisors)})
    from robostar_generator.model import NextScaleGenerator

    net = NextScaleGenerator(cfg, gen.network.backbone)
    torch.manual_seed(0)
    return SignGenerator(net.eval(), gen.tokenizer, gen.retriever)


def timed(fn, repeats: int) -> tuple[float, float]:
    """Median (wall, CPU) seconds of ``fn()``; CPU time is robust to a shared, loaded machine."""
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu))


def first_frame_seconds(gen: SignGenerator, text: str, L: int) -> tuple[float, float]:
    """(time to the first final streamed frame, time to the first finest token) [s]."""
    from robostar_generator.tokenizer.streaming import StreamingDecoder

    dec = StreamingDecoder(gen.tokenizer)
    t0 = time.perf_counter()
    first_token = None
    for chunk in gen.generate_stream(text, length=L, chunk_tokens=1):
        if first_token is None:
            first_token = time.perf_counter() - t0
        frames = dec.push(chunk.tokens)
        if chunk.final and len(frames) == 0:
            frames = dec.finish()
        if len(frames):
            return time.perf_counter() - t0, first_token
    return time.perf_counter() - t0, first_token or 0.0


def bench(gen: SignGenerator, name: str, args) -> dict:
    texts = [args.text] * args.batch
    fps = gen.config.fps
    rows = []
    gen.generate(texts[:1], lengths=[5])  # warm-up
    for L in tqdm(args.lengths, desc=name, file=sys.stderr):
        L = min(L, gen.config.max_tokens)
        steps = sum(max(1, -(-L // d)) for d in gen.config.divisors)
        gen.use_cache = True
        wall, cpu = timed(lambda L=L: gen.generate(texts, lengths=[L] * len(texts)), args.repeats)
        row = {
            "L_M": L,
            "motion_seconds": 4 * L / fps,
            "decoder_steps": steps,
            "wall_s_per_sentence_cached": wall / len(texts),
            "cpu_s_per_sentence_cached": cpu / len(texts),
            "motion_seconds_per_cpu_second": 4 * L / fps * len(texts) / cpu,
            "motion_seconds_per_wall_second": 4 * L / fps * len(texts) / wall,
        }
        if not args.no_uncached:
            gen.use_cache = False
            pw, pc = timed(lambda L=L: gen.generate(texts, lengths=[L] * len(texts)), 1)
            gen.use_cache = True
            row["wall_s_per_sentence_uncached"] = pw / len(texts)
            row["cpu_s_per_sentence_uncached"] = pc / len(texts)
            row["kv_cache_speedup_cpu"] = pc / cpu
        c0 = time.process_time()
        ff, ft = first_frame_seconds(gen, args.text, L)
        row["cpu_s_to_first_final_frame"] = time.process_time() - c0
        row["time_to_first_final_frame_s"] = ff
        row["time_to_first_finest_token_s"] = ft
        rows.append(row)
    return {
        "model": name,
        "divisors": list(gen.config.divisors),
        "rows": rows,
        "peak_rss_mib": peak_mib(),
    }


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    torch.set_num_threads(args.threads)
    if args.checkpoint:
        gen = SignGenerator.load(args.checkpoint)
    else:
        gen = fresh((8, 4, 2, 1), args.backbone, args.tokenizer)
    gen.network.eval()
    n_params = sum(p.numel() for p in gen.network.parameters())
    out = {
        "machine": {
            "threads": args.threads,
            "cpu_count": os.cpu_count(),
            "load_average_1min_at_start": os.getloadavg()[0],
            "torch": torch.__version__,
        },
        "parameters": n_params,
        "backbone": gen.config.backbone.kind,
        "batch": args.batch,
        "peak_rss_after_load_mib": peak_mib(),
        "results": [bench(gen, "next-scale", args)],
    }
    if tuple(gen.config.divisors) != (1,):
        out["results"].append(bench(with_divisors(gen, (1,)), "single-scale", args))
    out["load_average_1min_at_end"] = os.getloadavg()[0]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
