#!/usr/bin/env python3
"""Benchmarks of the motion/data layer; prints one JSON object.

Measures:

Wall-clock and process CPU seconds are both given: on a shared machine the wall time
includes waiting for a core.

* ``fk_seconds``: built-in skeleton FK of ``--fk-sequences`` sequences of 160 frames;
* ``synthsign``: corpus construction (inventory + sentences), rendering of every split,
  frames per second of rendering, and the corpus statistics;
* ``sign_distance_min_m``: smallest RMS hand-keypoint distance between two words' signs;
* ``fingerspelling``: fit error [mm] of the shipped A-Z alphabet (mean/max over letters);
* ``how2sign``: write + load of a split in the per-frame pickle layout (frames per second).

Example: ``python scripts/bench_data.py --n-sentences 3000``
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np

from robostar_core.motion.fk import BuiltinSkeleton
from robostar_data.how2sign import load_split, write_split
from robostar_data.synth import SPLITS, SynthSign
from robostar_data.synth.alphabet_fit import default_alphabet


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--n-sentences", type=int, default=3000, help="SynthSign size (default 3000)")
    p.add_argument("--fk-sequences", type=int, default=1000, help="FK sequences of 160 frames")
    p.add_argument("--how2sign-clips", type=int, default=50, help="clips written/loaded")
    args = p.parse_args(argv)
    out: dict[str, object] = {}

    sk = BuiltinSkeleton()
    x = np.random.default_rng(0).normal(0, 0.5, (160, 133)).astype(np.float32)
    t, c = time.perf_counter(), time.process_time()
    for _ in range(args.fk_sequences):
        sk.forward(x)
    out["fk_seconds"] = {
        "sequences": args.fk_sequences,
        "frames_each": 160,
        "wall_seconds": time.perf_counter() - t,
        "cpu_seconds": time.process_time() - c,
    }

    t = time.perf_counter()
    corpus = SynthSign(0, n_sentences=args.n_sentences)
    t_build = time.perf_counter() - t
    t, c = time.perf_counter(), time.process_time()
    frames = sum(m.n_frames for s in SPLITS for m in corpus.split(s))
    t_render, c_render = time.perf_counter() - t, time.process_time() - c
    out["synthsign"] = {
        "build_seconds": t_build,
        "render_seconds": t_render,
        "render_cpu_seconds": c_render,
        "render_frames_per_second": frames / t_render,
        "stats": corpus.stats(),
    }
    out["sign_distance_min_m"] = float(corpus.sign_distances().min())
    alphabet = default_alphabet()
    out["fingerspelling"] = {
        "mean_rmse_mm": alphabet.mean_rmse_mm,
        "max_rmse_mm": max(alphabet.rmse_mm.values()),
        "worst_letter": max(alphabet.rmse_mm, key=alphabet.rmse_mm.get),
    }
    clips = corpus.split("train")[: args.how2sign_clips]
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        write_split(tmp, "train", clips)
        t_write = time.perf_counter() - t
        t = time.perf_counter()
        back = load_split(tmp, "train")
        t_load = time.perf_counter() - t
    n = sum(m.n_frames for m in back)
    out["load_average_1min"] = os.getloadavg()[0]
    out["how2sign"] = {
        "clips": len(back),
        "write_frames_per_second": n / t_write,
        "load_frames_per_second": n / t_load,
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
