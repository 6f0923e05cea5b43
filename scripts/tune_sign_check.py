#!/usr/bin/env python3
"""Choose the sign check's distractors and tolerance on validation data (never on test).

For each (distractors, tolerance) of the grid, every sentence of the SynthSign validation split
and of a validation draw of word lists (random word orders, seed 99, the out-of-grammar test
set excluded) goes through the generator node's token stream with the check, and the complete
motion is scored by word recall (joint rotations; :mod:`robostar_eval.word_recall`,
its own distractor draw) and, on the val split, by DTW-JPE against its ground truth (what a
sign put in costs where the model had it right). Also counted: signs put in for words the model
had already signed by that metric (a word then signed twice). Prints one JSON row per setting.

``--oracle`` adds a row for a check that puts in exactly the words the metric finds missing
(its own query and distractors; placement as the check's): what splicing dictionary signs can
at best do for recall and costs in DTW-JPE, whatever the detector.

Example:
    .venv/bin/python scripts/tune_sign_check.py --n 40 --distractors 12 20 30 --tolerance 0 1
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import torch

from robostar_generator.sign_check import SignCheck


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--checkpoint", type=Path, help="generator checkpoint (default: embedded)")
    p.add_argument("--n", type=int, default=40, help="sentences of each validation set")
    p.add_argument("--distractors", type=int, nargs="+", default=[12, 20, 30])
    p.add_argument("--tolerance", type=int, nargs="+", default=[0, 1])
    p.add_argument("--synth-cache", type=Path, default=Path("outputs/cache/synthsign"))
    p.add_argument("--threads", type=int, default=1)
    p.add_argument(
        "--oracle", action="store_true", help="also the check that knows the metric's misses"
    )
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)

    from robostar_baselines.lexicon import LexiconConcatenation
    from robostar_data.synth import SynthSign
    from robostar_data.synth.word_lists import word_lists
    from robostar_eval.out_of_grammar import load_set
    from robostar_eval.suite import EvalSuite, product_motion
    from robostar_eval.word_recall import WordRecall
    from robostar_generator.assets import default_generator
    from robostar_generator.model import SignGenerator

    corpus = SynthSign.cached(args.synth_cache, 0)
    recall = WordRecall.from_lexicon(LexiconConcatenation.from_synthsign(corpus))
    suite = EvalSuite(corpus.split("val")[: args.n], drop_constant_dims=True)

    def jpe(motions) -> dict:
        row, _ = suite.score(motions)
        return {
            "val_jpe_body": round(row["jpe_body"], 3),
            "val_jpe_hand": round(row["jpe_hand"], 3),
        }

    held = [s["text"] for s in load_set()["sentences"]]
    sets = {
        "val": corpus.sentences("val")[: args.n],
        "val_word_lists": [w.text for w in word_lists(corpus, args.n, seed=99, exclude=held)],
    }
    gen = SignGenerator.load(args.checkpoint or default_generator())
    plain = {k: [product_motion(gen, t, check=None) for t in v] for k, v in sets.items()}
    base = {k: recall.score(plain[k], v) for k, v in sets.items()}
    print(
        json.dumps(
            {"check": None} | {k: round(s.recall, 4) for k, s in base.items()} | jpe(plain["val"])
        )
    )
    if args.oracle:
        row = {"check": "oracle"}
        oracle = _Oracle(gen.tokenizer, gen.retriever)  # one instance: its sign queries cached
        for k, texts in sets.items():
            missed = set(base[k].missed)
            motions = []
            for i, t in enumerate(texts):
                oracle.missing = {w for j, w in missed if j == i}
                motions.append(product_motion(gen, t, check=oracle))
            row[k] = round(recall.score(motions, texts).recall, 4)
            if k == "val":
                row |= jpe(motions)
        print(json.dumps(row), flush=True)
    for n in args.distractors:
        for tol in args.tolerance:
            check = SignCheck(gen.tokenizer, gen.retriever, n_distractors=n, tolerance=tol)
            row: dict = {"distractors": n, "tolerance": tol}
            for k, texts in sets.items():
                signed_before = {
                    (i, w) for i, t in enumerate(texts) for w in recall.sentence_words(t)
                } - set(base[k].missed)
                twice = 0
                motions = []
                for i, t in enumerate(texts):
                    inserted: list = []
                    motions.append(product_motion(gen, t, check=_Recording(check, inserted)))
                    twice += sum((i, x.key) in signed_before for x in inserted)
                row[k] = round(recall.score(motions, texts).recall, 4)
                row[f"{k}_signed_twice"] = twice
                if k == "val":
                    row |= jpe(motions)
            print(json.dumps(row), flush=True)
    return 0


class _Oracle(SignCheck):
    """A sign check whose detector is the metric: ``missing`` are the words it puts in."""

    def __init__(self, tokenizer, retriever) -> None:
        super().__init__(tokenizer, retriever)
        self.missing: set[str] = set()  # set per sentence

    def find(self, motion, text):
        found = super().find(motion, text)
        return [dataclasses.replace(m, signed=m.key not in self.missing) for m in found]


class _Recording:
    """A sign check that also records its insertions (for the signed-twice count)."""

    def __init__(self, check, sink: list) -> None:
        self._check, self._sink = check, sink
        self.hold_tokens = check.hold_tokens

    def amend(self, finest, text, *, earliest=0):
        out, inserts = self._check.amend(finest, text, earliest=earliest)
        self._sink.extend(inserts)
        return out, inserts

    def pyramid(self, finest, divisors):
        return self._check.pyramid(finest, divisors)


if __name__ == "__main__":
    sys.exit(main())
