#!/usr/bin/env python3
"""Benchmark what the opt-in sign check costs the generator node's token stream, as JSON.

For SynthSign test sentences, each streamed twice in alternation through
:func:`robostar_generator.token_stream.token_stream` (the generator node's path: spelling
plan, streamed chunks), without and with :class:`robostar_generator.sign_check.SignCheck`:
the time until the first ``--first-tokens`` finest tokens are out (enough for the first final
motion frame: the tokenizer's decoder looks 3 tokens ahead) and until the complete message,
medians [s], with the per-sentence ratio of the first. One CPU thread by default.

    .venv/bin/python scripts/bench_sign_check.py --sentences 20
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoint", default="", help="generator checkpoint (default: embedded)")
    p.add_argument("--sentences", type=int, default=20, help="SynthSign test sentences")
    p.add_argument("--first-tokens", type=int, default=4, help="finest tokens counted as first")
    p.add_argument("--distractors", type=int, default=30, help="the check's distractor signs")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    args = p.parse_args(argv)

    import torch

    torch.set_num_threads(args.threads)
    from robostar_data.synth import SynthSign
    from robostar_generator.assets import default_generator
    from robostar_generator.model import SignGenerator
    from robostar_generator.sign_check import SignCheck
    from robostar_generator.token_stream import known_word_test, token_stream

    gen = SignGenerator.load(args.checkpoint or default_generator())
    if gen.retriever is None:
        raise SystemExit("bench_sign_check: the checkpoint has no sign dictionary (retrieval)")
    check = SignCheck(gen.tokenizer, gen.retriever, n_distractors=args.distractors)
    known = known_word_test(gen)
    texts = [str(t) for t in SynthSign(0).sentences("test")[: args.sentences]]
    first: dict[str, list[float]] = {"off": [], "on": []}
    complete: dict[str, list[float]] = {"off": [], "on": []}
    for text in texts:
        for name, c in (("off", None), ("on", check)):
            t0, t_first = time.perf_counter(), None
            for msg in token_stream(gen, text, known=known, check=c):
                if t_first is None and msg.finest_available >= args.first_tokens:
                    t_first = time.perf_counter() - t0
            t_done = time.perf_counter() - t0
            first[name].append(t_done if t_first is None else t_first)
            complete[name].append(t_done)
    ratios = [a / b for a, b in zip(first["on"], first["off"], strict=True)]
    report = {
        "sentences": len(texts),
        "threads": args.threads,
        "distractors": args.distractors,
        "first_tokens": args.first_tokens,
        "first_s": {k: round(statistics.median(v), 4) for k, v in first.items()},
        "first_ratio_median": round(statistics.median(ratios), 3),
        "complete_s": {k: round(statistics.median(v), 4) for k, v in complete.items()},
    }
    json.dump(report, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
