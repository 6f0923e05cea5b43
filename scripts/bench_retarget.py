#!/usr/bin/env python
"""Benchmark and evaluate the retargeter; prints one JSON object.

Sections (``--what``, default all):

* ``throughput``: frames/s of ``Retargeter.retarget`` (arms + hands, collision avoidance
  on) over SynthSign test sentences on one thread (BLAS/OpenMP threads pinned to 1 before
  numpy loads), best of ``--repeats``; also arms-only and streaming (``retarget_frame``).
  Target: >= 50x real time at 24 fps (1200 frames/s).
* ``table6``: the paper's Table 6 retargeting rows on SynthSign GT motion: elbow / wrist
  position error [cm], wrist orientation geodesic error [deg] (mean +- std over
  sequences), fraction of arm-joint entries on a bound; with ``--generator CKPT`` the same
  rows for the motion that checkpoint generates from the same sentences' text.
* ``fingerspelling``: the 26 real ASL letters on the robot right hand, fingertip error
  after palm normalisation per letter [mm].

Example: ``python scripts/bench_retarget.py --sequences 15 --repeats 3``.
"""

from __future__ import annotations

import argparse
import os
import sys


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--what", choices=["all", "throughput", "table6", "fingerspelling"],
                   default="all")  # fmt: skip
    p.add_argument("--sequences", type=int, default=15, help="SynthSign sentences to use")
    p.add_argument("--split", default="test", help="SynthSign split")
    p.add_argument("--seed", type=int, default=0, help="SynthSign corpus seed")
    p.add_argument("--repeats", type=int, default=3, help="throughput: best of N runs")
    p.add_argument("--stream-frames", type=int, default=240, help="streaming frames to time")
    p.add_argument("--chunk", type=int, default=8,
                   help="streaming: frames per retarget_frames call (a decoded chunk)")  # fmt: skip
    p.add_argument("--threads", type=int, default=1, help="BLAS/OpenMP threads")
    p.add_argument("--robot", default=None, help="robot MJCF (default: embedded G1 + Wuji)")
    p.add_argument("--max-iterations", type=int, default=None, help="arm QP iteration cap")
    p.add_argument("--generator", default=None,
                   help="table6: also score motion a SignGenerator checkpoint generates from "
                        "the same sentences ('default' = the embedded default)")  # fmt: skip
    return p.parse_args()


def main() -> int:
    args = _parse()
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(args.threads)
    import json
    import time

    import numpy as np
    from tqdm import tqdm

    from robostar_data.synth.corpus import SynthSign
    from robostar_retarget import ArmIKConfig, RetargetConfig, Retargeter, load_robot
    from robostar_retarget.letter_check import check_letters, default_letter_poses
    from robostar_retarget.metrics import table6_rows

    model, spec = load_robot(args.robot)
    out: dict[str, object] = {
        "robot": spec.source or "embedded g1_wuji",
        "threads": args.threads,
        "cpu_count": os.cpu_count(),
        "load_average_start": os.getloadavg(),
    }
    motions = []
    if args.what in ("all", "throughput", "table6"):
        corpus = SynthSign(seed=args.seed)
        motions = corpus.split(args.split)[: args.sequences]
        out["motions"] = {
            "split": args.split,
            "sequences": len(motions),
            "frames": int(sum(m.n_frames for m in motions)),
            "fps": motions[0].fps if motions else None,
        }
    arm_cfg = ArmIKConfig()
    if args.max_iterations is not None:
        arm_cfg = ArmIKConfig(max_iterations=args.max_iterations)
    cfg = RetargetConfig(arm=arm_cfg)
    out["arm_max_iterations"] = arm_cfg.max_iterations
    rt = Retargeter(spec, model=model, config=cfg)
    if args.what in ("all", "throughput"):
        frames = sum(m.n_frames for m in motions)
        fps = motions[0].fps

        def best_rate(r: Retargeter, label: str) -> tuple[float, float]:
            """(frames per wall second, frames per CPU second of this process), best run."""
            best_wall = best_cpu = np.inf
            for _ in tqdm(range(args.repeats), desc=label, file=sys.stderr):
                t0, c0 = time.perf_counter(), time.process_time()
                for m in motions:
                    r.retarget(m)
                best_wall = min(best_wall, time.perf_counter() - t0)
                best_cpu = min(best_cpu, time.process_time() - c0)
            return frames / best_wall, frames / best_cpu

        full, full_cpu = best_rate(rt, "arms+hands")
        arms_only = Retargeter(spec, model=model, config=RetargetConfig(arm=arm_cfg, hands=False))
        arms, arms_cpu = best_rate(arms_only, "arms")
        stream = np.concatenate([m.data for m in motions])[: args.stream_frames]
        rt.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        for x in tqdm(stream, desc="streaming, frame by frame", file=sys.stderr):
            rt.retarget_frame(x, fps=fps)
        frame_rate = len(stream) / (time.perf_counter() - t0)
        # what the retarget node does: each decoded chunk at once (retarget_frames)
        rt.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        for i in tqdm(range(0, len(stream), args.chunk), desc="streaming", file=sys.stderr):
            rt.retarget_frames(stream[i : i + args.chunk], fps=fps)
        stream_rate = len(stream) / (time.perf_counter() - t0)
        stream_cpu = len(stream) / (time.process_time() - c0)
        out["throughput"] = {
            "note": "wall rates include waiting for a shared, loaded CPU; cpu rates count "
            "only this process's CPU time (closer to an idle core)",
            "frames_per_s": full,
            "x_realtime": full / fps,
            "frames_per_cpu_s": full_cpu,
            "x_realtime_cpu": full_cpu / fps,
            "target_x_realtime": 50.0,
            "arms_only_frames_per_s": arms,
            "arms_only_frames_per_cpu_s": arms_cpu,
            "streaming_frames_per_s": stream_rate,
            "streaming_chunk_frames": args.chunk,
            "streaming_frame_by_frame_frames_per_s": frame_rate,
            "streaming_frames_per_cpu_s": stream_cpu,
            "streaming_x_realtime": stream_rate / fps,
            "collision_avoidance": rt.config.arm.collision_avoidance,
            "qp_solver": rt.config.arm.solver,
        }
    if args.what in ("all", "table6"):

        def table6(clips, key: str) -> None:
            rt.reset()
            trajs = [rt.retarget(m) for m in tqdm(clips, desc=key, file=sys.stderr)]
            out[key] = table6_rows(trajs, spec)
            out[key]["unreachable_frames"] = int(
                sum(len(t.report.unreachable_frames) for t in trajs)
            )
            out[key]["qp_failures"] = int(sum(len(t.report.qp_failures) for t in trajs))
            out[key]["mean_qp_iterations"] = float(
                np.mean(np.concatenate([t.report.iterations for t in trajs]))
            )

        table6(motions, "table6_gt")
        if args.generator:
            from robostar_generator.assets import resolve
            from robostar_generator.model import SignGenerator

            ckpt = resolve(args.generator, "generator")
            generator = SignGenerator.load(ckpt)
            generated = [g.motion for g in generator.generate([m.text for m in motions])]
            out["generator"] = str(ckpt)
            table6(generated, "table6_generated")
    if args.what in ("all", "fingerspelling"):
        res = check_letters(rt, default_letter_poses())
        out["fingerspelling"] = {
            "per_letter_mean_tip_error_mm": {
                c: round(r.mean_tip_error_mm, 2) for c, r in res.items()
            },
            "per_letter_tip_error_mm": {
                c: r.tip_error_mm.round(1).tolist() for c, r in res.items()
            },
            "mean_tip_error_mm": float(np.mean([r.mean_tip_error_mm for r in res.values()])),
            "median_tip_error_mm": float(
                np.median(np.concatenate([r.tip_error_mm for r in res.values()]))
            ),
        }
    out["load_average_end"] = os.getloadavg()
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
