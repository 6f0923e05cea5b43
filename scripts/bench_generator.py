#!/usr/bin/env python
"""Benchmark generator inference on this machine and print JSON.

For the model (a checkpoint, or the embedded default architecture freshly initialised: the
compute does not depend on the weights) and the same architecture with divisors (1,), at
several finest-scale lengths L_M (fixed through the user-length override):

- decoder steps per sentence (sum of the scale lengths);
- wall and CPU time per sentence [s] with the KV cache on and off (CPU time, one thread,
  is the number to compare on a shared machine; wall time includes waiting for the CPU);
- seconds of motion generated per second of compute (4 L_M frames at the model's fps);
- time to the first *final* streamed motion frame [s] (generate_stream, wavefront order by
  default, + the tokenizer's StreamingDecoder: a frame is final once the conv decoder has its
  lookahead of tokens), median of --repeats runs; with ``--baseline CKPT`` the same for another
  checkpoint decoded in scale order (the code before wavefront decoding) and the ratio, the
  two timed in alternating runs (the ratio of medians and the median of per-pair ratios);
  with ``--baseline-rev REV`` the same against the product as it was at a git revision: that
  revision's ``src/`` (``git archive``) and its embedded default, timed in a child process that
  imports the old code, in runs alternating with the model's;
- peak resident memory of the process [MiB] (ru_maxrss, after each configuration).

Example:
    python scripts/bench_generator.py --lengths 10 25 50 --repeats 2 > bench.json
    python scripts/bench_generator.py --checkpoint outputs/gen/best --batch 4
    python scripts/bench_generator.py --checkpoint src/robostar_generator/assets/default/generator \
        --first-frame-only --baseline-rev e4aba3f --repeats 25
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from robostar_generator.model import BackboneConfig, GeneratorConfig, SignGenerator
from robostar_generator.tokenizer.streaming import StreamingDecoder

SENTENCE = "my friend and i will meet at the library tomorrow morning"
# --sentences N: first-frame pairs cycle through these (SynthSign vocabulary), so every run can
# be a sentence the model has not just seen (no cache of the previous run helps)
SENTENCES = (
    SENTENCE,
    "Goodbye later your son will pay their bear again.",
    "Her soldier loves nine wolfs in the winter.",
    "Bella will drive to the mountain soon because she walks again.",
    "In the fall our driver only brings the pink bread.",
    "The dirty parent has hundred windows at the house.",
    "On friday the free artist will cry but her monkey is there.",
    "Does her son prefer world?",
)
WARM_UP = "good morning"  # the warm-up run's sentence, never timed
DEFAULT_CHECKPOINT = "src/robostar_generator/assets/default/generator"
ROOT = Path(__file__).resolve().parents[1]

# The child process of --baseline-rev: it imports the revision's robostar_generator (only the
# calls every revision since streaming has: SignGenerator.load, generate_stream with length
# and chunk_tokens, StreamingDecoder.push / finish) and times one first final frame per line
# read from stdin, after two warm-up runs.
_REVISION_TIMER = """
import os, sys, time
import torch
os.environ.setdefault("HF_HUB_OFFLINE", "1")
torch.set_num_threads(int(sys.argv[3]))
from robostar_generator.model import SignGenerator
from robostar_generator.tokenizer.streaming import StreamingDecoder
gen = SignGenerator.load(sys.argv[1])
gen.network.eval()
text, L = sys.argv[2], int(sys.argv[4])
def first_frame(text=text):
    dec = StreamingDecoder(gen.tokenizer)
    t0, c0 = time.perf_counter(), time.process_time()
    for chunk in gen.generate_stream(text, length=L, chunk_tokens=1):
        frames = dec.push(chunk.tokens)
        if chunk.final and len(frames) == 0:
            frames = dec.finish()
        if len(frames):
            break
    return time.perf_counter() - t0, time.process_time() - c0
first_frame(); first_frame()
print("ready", flush=True)
for line in sys.stdin:
    print("%.9f %.9f" % first_frame(line.rstrip("\\n")), flush=True)
"""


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
    p.add_argument(
        "--order", choices=("wavefront", "scale"), default="wavefront",
        help="decoding order of the streamed first-frame timing (the product streams wavefront)",
    )  # fmt: skip
    p.add_argument(
        "--baseline", type=Path,
        help="another checkpoint whose time to the first final frame is measured in the same "
        "run (scale order, as the code before wavefront decoding), with the ratio",
    )  # fmt: skip
    p.add_argument(
        "--baseline-rev", metavar="REV",
        help="a git revision of this repository whose code and embedded default are timed to the "
        "first final frame in a child process, alternating with the model (the product as it was)",
    )  # fmt: skip
    p.add_argument(
        "--baseline-rev-checkpoint", default=DEFAULT_CHECKPOINT,
        help="the checkpoint inside that revision (default: its embedded default)",
    )  # fmt: skip
    p.add_argument(
        "--sentences", type=int, default=1, metavar="N",
        help=f"the first-frame pairs cycle through the first N of {len(SENTENCES)} built-in "
        "sentences (1: --text every time; with N > 1 caches of the previous run do not help)",
    )  # fmt: skip
    p.add_argument("--first-frame-only", action="store_true", help="only the first-frame timings")
    p.add_argument(
        "--guidance", type=float, default=None,
        help="classifier-free guidance scale of the model (default: the checkpoint's sampling)",
    )  # fmt: skip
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


def first_frame_seconds(
    gen: SignGenerator, text: str, L: int, order: str = "wavefront"
) -> tuple[float, float]:
    """(time to the first final streamed frame, time to the first finest token) [s]."""
    from robostar_generator.tokenizer.streaming import StreamingDecoder

    dec = StreamingDecoder(gen.tokenizer)
    t0 = time.perf_counter()
    first_token = None
    for chunk in gen.generate_stream(text, length=L, chunk_tokens=1, order=order):
        if first_token is None:
            first_token = time.perf_counter() - t0
        frames = dec.push(chunk.tokens)
        if chunk.final and len(frames) == 0:
            frames = dec.finish()
        if len(frames):
            return time.perf_counter() - t0, first_token
    return time.perf_counter() - t0, first_token or 0.0


def first_frame_timing(
    gen: SignGenerator, text: str, L: int, order: str, repeats: int
) -> tuple[float, float, float]:
    """Medians over ``repeats`` runs (after one warm-up) of: wall time to the first final frame,
    wall time to the first finest token, CPU time to the first final frame [s]."""
    first_frame_seconds(gen, text, L, order)
    walls, tokens, cpus = [], [], []
    for _ in range(max(1, repeats)):
        c0 = time.process_time()
        ff, ft = first_frame_seconds(gen, text, L, order)
        cpus.append(time.process_time() - c0)
        walls.append(ff)
        tokens.append(ft)
    return float(np.median(walls)), float(np.median(tokens)), float(np.median(cpus))


def alternate(
    time_base: Callable[[str], tuple[float, float]],
    time_model: Callable[[str], tuple[float, float]],
    texts: list[str],
    repeats: int,
) -> dict[str, tuple[list[float], list[float]]]:
    """``repeats`` pairs of (wall, CPU) timings, baseline and model in alternating order, so
    that a change of machine load during the benchmark hits both alike; pair k times
    ``texts[k % len(texts)]`` on both. Returns {"base" | "model": (walls, cpus)}."""
    runs: dict[str, tuple[list[float], list[float]]] = {"base": ([], []), "model": ([], [])}
    timers = {"base": time_base, "model": time_model}
    for k in range(max(1, repeats)):
        text = texts[k % len(texts)]
        for name in ("base", "model") if k % 2 == 0 else ("model", "base"):
            wall, cpu = timers[name](text)
            runs[name][0].append(wall)
            runs[name][1].append(cpu)
    return runs


def timed_first_frame(gen: SignGenerator, L: int, order: str) -> Callable[[str], tuple]:
    """``text -> (wall, CPU)`` seconds to the first final frame of ``gen`` in this process."""

    def run(text: str) -> tuple[float, float]:
        c0 = time.process_time()
        wall = first_frame_seconds(gen, text, L, order)[0]
        return wall, time.process_time() - c0

    return run


def paired_first_frame(
    base: SignGenerator, gen: SignGenerator, texts: list[str], L: int, order: str, repeats: int
) -> tuple[tuple[float, float], tuple[float, float], float]:
    """Baseline (scale order) and model timed in alternating runs (:func:`alternate`).

    Returns (baseline wall, baseline CPU), (model wall, model CPU) medians [s] and the median of
    the per-pair wall ratios model / baseline.
    """
    for g, o in ((base, "scale"), (gen, order)):
        first_frame_seconds(g, WARM_UP, L, o)
    runs = alternate(
        timed_first_frame(base, L, "scale"), timed_first_frame(gen, L, order), texts, repeats
    )
    (bw, bc), (mw, mc) = runs["base"], runs["model"]
    ratios = np.asarray(mw) / np.asarray(bw)
    return (
        (float(np.median(bw)), float(np.median(bc))),
        (float(np.median(mw)), float(np.median(mc))),
        float(np.median(ratios)),
    )


def resolve_revision(rev: str) -> str:
    """The full commit id of ``rev`` in this repository (SystemExit when there is none)."""
    sha = subprocess.run(
        ["git", "rev-parse", "--verify", f"{rev}^{{commit}}"],
        cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    if sha.returncode != 0:
        raise SystemExit(f"--baseline-rev {rev!r}: not a revision of {ROOT} ({sha.stderr.strip()})")
    return sha.stdout.strip()


def revision_source(rev: str, into: Path) -> tuple[str, Path]:
    """Extract ``src/`` of git revision ``rev`` of this repository into ``into``; return the
    full commit id and the extracted ``src`` folder."""
    commit = resolve_revision(rev)
    tar = into / "src.tar"
    with tar.open("wb") as f:
        subprocess.run(["git", "archive", commit, "src"], cwd=ROOT, stdout=f, check=True)
    with tarfile.open(tar) as t:
        t.extractall(into, filter="data")
    return commit, into / "src"


class RevisionTimer:
    """A child process running another revision's code: each :meth:`time` is one first final
    frame (wall, CPU seconds) measured there."""

    def __init__(self, src: Path, checkpoint: Path, text: str, L: int, threads: int) -> None:
        env = {**os.environ, "PYTHONPATH": str(src), "HF_HUB_OFFLINE": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _REVISION_TIMER, str(checkpoint), text, str(threads), str(L)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=src.parent,
        )  # fmt: skip
        if self._line() != "ready":
            raise SystemExit(f"the revision's timer did not start (exit {self.proc.poll()})")

    def _line(self) -> str:
        line = self.proc.stdout.readline()
        if not line:
            raise SystemExit(f"the revision's timer stopped (exit {self.proc.wait()})")
        return line.strip()

    def time(self, text: str) -> tuple[float, float]:
        self.proc.stdin.write(text.replace("\n", " ") + "\n")
        self.proc.stdin.flush()
        wall, cpu = self._line().split()
        return float(wall), float(cpu)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def pair_texts(args) -> list[str]:
    """The sentences the first-frame pairs cycle through: --text, or the first --sentences."""
    return [args.text] if args.sentences <= 1 else list(SENTENCES[: args.sentences])


def first_frame_vs_revision(gen: SignGenerator, args) -> dict:
    """The model against ``--baseline-rev``: alternating runs, medians and per-pair ratios."""
    L = 25
    with tempfile.TemporaryDirectory(prefix="robostar-rev-") as tmp:
        commit, src = revision_source(args.baseline_rev, Path(tmp))
        checkpoint = src.parent / args.baseline_rev_checkpoint
        if not (checkpoint / "generator.json").is_file():
            raise SystemExit(f"{args.baseline_rev_checkpoint} is not a generator at {commit[:12]}")
        timer = RevisionTimer(src, checkpoint, WARM_UP, L, args.threads)
        try:
            first_frame_seconds(gen, WARM_UP, L, args.order)
            runs = alternate(
                timer.time, timed_first_frame(gen, L, args.order), pair_texts(args), args.repeats
            )
        finally:
            timer.close()
    (bw, bc), (mw, mc) = runs["base"], runs["model"]
    return {
        "L_M": L,
        "sentences": pair_texts(args),
        "baseline_rev": args.baseline_rev,
        "baseline_commit": commit,
        "baseline_checkpoint": args.baseline_rev_checkpoint,
        "baseline_time_to_first_final_frame_s": float(np.median(bw)),
        "baseline_cpu_s_to_first_final_frame": float(np.median(bc)),
        "model_order": args.order,
        "model_time_to_first_final_frame_s": float(np.median(mw)),
        "model_cpu_s_to_first_final_frame": float(np.median(mc)),
        "ratio_wall": float(np.median(mw) / np.median(bw)),
        "ratio_cpu": float(np.median(mc) / np.median(bc)),
        "ratio_wall_paired_median": float(np.median(np.asarray(mw) / np.asarray(bw))),
    }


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
        ff, ft, cpu_ff = first_frame_timing(gen, args.text, L, args.order, args.repeats)
        row["cpu_s_to_first_final_frame"] = cpu_ff
        row["time_to_first_final_frame_s"] = ff
        row["time_to_first_finest_token_s"] = ft
        row["lookahead_tokens"] = StreamingDecoder(gen.tokenizer).lookahead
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
    if args.baseline_rev:
        resolve_revision(args.baseline_rev)  # fail before loading anything
    torch.set_num_threads(args.threads)
    if args.checkpoint:
        gen = SignGenerator.load(args.checkpoint)
    else:
        gen = fresh((8, 4, 2, 1), args.backbone, args.tokenizer)
    gen.network.eval()
    if args.guidance is not None:
        gen.sampling = dataclasses.replace(gen.sampling, guidance=args.guidance)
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
        "sampling": dataclasses.asdict(gen.sampling),
        "peak_rss_after_load_mib": peak_mib(),
        "results": [] if args.first_frame_only else [bench(gen, "next-scale", args)],
    }
    if tuple(gen.config.divisors) != (1,) and not args.first_frame_only:
        out["results"].append(bench(with_divisors(gen, (1,)), "single-scale", args))
    if args.baseline:
        base = SignGenerator.load(args.baseline)
        base.network.eval()
        L = 25
        (b_ff, b_cpu), (n_ff, n_cpu), paired = paired_first_frame(
            base, gen, pair_texts(args), L, args.order, args.repeats
        )
        out["first_frame_vs_baseline"] = {
            "L_M": L,
            "sentences": pair_texts(args),
            "baseline": str(args.baseline),
            "baseline_order": "scale",
            "baseline_lookahead_tokens": StreamingDecoder(base.tokenizer).lookahead,
            "baseline_time_to_first_final_frame_s": b_ff,
            "baseline_cpu_s_to_first_final_frame": b_cpu,
            "model_order": args.order,
            "model_lookahead_tokens": StreamingDecoder(gen.tokenizer).lookahead,
            "model_time_to_first_final_frame_s": n_ff,
            "model_cpu_s_to_first_final_frame": n_cpu,
            "ratio_wall": n_ff / b_ff,
            "ratio_cpu": n_cpu / b_cpu,
            "ratio_wall_paired_median": paired,
        }
    if args.baseline_rev:
        out["first_frame_vs_revision"] = first_frame_vs_revision(gen, args)
    out["load_average_1min_at_end"] = os.getloadavg()[0]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
