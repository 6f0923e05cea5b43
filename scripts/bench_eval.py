#!/usr/bin/env python
"""Benchmark of the geometric metrics: seconds to score N test sequences, printed as JSON.

Motions are smooth synthetic 133-D sequences (lengths uniform around ``--mean-frames``),
turned into joints with the built-in FK; predictions and references are different motions,
so every DTW path and Procrustes fit does real work. Reports wall and process-CPU seconds
of the geometric metrics (the CPU time is the figure to compare on a shared machine) and
the share spent in the JPE costs, the per-frame-pair Procrustes (PA) costs and the DTW.

    .venv/bin/python scripts/bench_eval.py --n 1000
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np
from tqdm.auto import tqdm

from robostar_core.motion import layout
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_eval.dynamics import dynamics_scores, fit_reference, zscore_stats
from robostar_eval.geometry import MetricJoints, geometry_scores


def _motion(rng: np.random.Generator, T: int) -> np.ndarray:
    t = np.arange(T)[:, None] / layout.DEFAULT_FPS
    freq = rng.uniform(0.2, 1.5, size=(3, layout.DIM))
    phase = rng.uniform(0, 2 * np.pi, size=(3, layout.DIM))
    amp = rng.uniform(0.05, 0.3, size=(3, layout.DIM))
    x = (amp[:, None] * np.sin(2 * np.pi * freq[:, None] * t[None] + phase[:, None])).sum(0)
    return x.astype(np.float32)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n", type=int, default=1000, help="number of test sequences")
    ap.add_argument("--mean-frames", type=int, default=160, help="average sequence length")
    ap.add_argument("--spread", type=int, default=40, help="lengths uniform in mean +- spread")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=1, help="processes for the geometry")
    args = ap.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    lo, hi = args.mean_frames - args.spread, args.mean_frames + args.spread + 1
    gts = [_motion(rng, int(rng.integers(lo, hi))) for _ in range(args.n)]
    preds = [_motion(rng, int(rng.integers(lo, hi))) for _ in range(args.n)]

    sk = BuiltinSkeleton()
    t0 = time.perf_counter()
    gj = [MetricJoints.from_motion(x, sk) for x in tqdm(gts, desc="fk gt")]
    pj = [MetricJoints.from_motion(x, sk) for x in tqdm(preds, desc="fk pred")]
    t_fk = time.perf_counter() - t0

    t0, c0 = time.perf_counter(), time.process_time()
    geo = geometry_scores(pj, gj, workers=args.workers, progress=True)
    t_geo, c_geo = time.perf_counter() - t0, time.process_time() - c0

    t0 = time.perf_counter()
    mean, std = zscore_stats(gts)
    dyn = dynamics_scores(preds, fit_reference(gts, mean=mean, std=std))
    t_dyn = time.perf_counter() - t0

    s = geo.seconds
    out = {
        "n_sequences": args.n,
        "workers": args.workers,
        "mean_frames_gt": float(np.mean([len(x) for x in gts])),
        "mean_frames_pred": float(np.mean([len(x) for x in preds])),
        "seconds_geometry": round(t_geo, 3),
        "cpu_seconds_geometry": round(c_geo, 3),  # this process only: meaningful for workers=1
        "seconds_fk": round(t_fk, 3),
        "seconds_dynamics": round(t_dyn, 3),
        "seconds_breakdown": {k: round(v, 3) for k, v in s.items()},
        "share_of_geometry": {
            "procrustes": round(s["pa_cost"] / t_geo, 3),
            "dtw": round(s["dtw"] / t_geo, 3),
            "jpe_cost": round(s["jpe_cost"] / t_geo, 3),
        },
        "scores": {**geo.summary(), **dyn.summary()},
        "cpu": platform.processor() or platform.machine(),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
