#!/usr/bin/env python
"""Score methods on a split and print the paper's Table 1 (Markdown) + write JSON.

``--lexicon NAME`` adds the zero-training lexicon-concatenation baseline
(``robostar_baselines.lexicon``: dictionary signs in English order, rest trimmed,
minimum-jerk transitions, fingerspelling for words the dictionary lacks). Each
``--method NAME=PATH`` is a generator checkpoint (a directory with ``generator.json``,
loadable with ``SignGenerator.load``; lengths predicted), a folder of ``<sequence
name>.npz`` predictions (array ``motion`` or ``data``, (T, 133)) or one ``.npz`` with an
array per sequence name. ``--tokenizer-recon
NAME=TOK.pt`` adds the tokenizer's reconstruction of the GT as a method row.

Word recall (``robostar_eval.word_recall``: the share of a sentence's dictionary
words whose sign is found in the motion, against distractor signs; "Words" over joint
rotations, "Words (joints)" over FK joints) is a column whenever the sign dictionary is known
(SynthSign; ``--no-word-recall`` to skip). ``--split out_of_grammar`` scores the shipped
out-of-grammar set (random word orders, long lists, repeats, names; references rendered by
SynthSign). A checkpoint method named in ``--product`` runs as the generator node does
(unknown words fingerspelled in), one named in ``--sign-check`` with the sign check on too.

Examples:
    robostar evaluate --synth --split test --backtranslator outputs/bt/best \\
        --tokenizer-recon "FSQ recon=outputs/tok/best.pt" --method "Ours=outputs/gen/best"
    robostar evaluate --how2sign /data/how2sign --split test --method PT=preds/pt/
    robostar evaluate --synth --split out_of_grammar --drop-constant-dims \\
        --method "model=D" --method "node=D" --product node --method "checked=D" \\
        --sign-check checked

Embodiment metrics (retargeting / simulation) join the table with ``--embodiment
NAME=metrics.json``: a JSON object of numbers, or of ``{"mean": m, "std": s}`` entries as
``robostar_retarget.metrics.table6_rows`` returns; keys ending in ``_max`` or named in
``--higher-better`` rank higher-is-better, others lower-is-better.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from robostar_core.motion import layout
from robostar_eval.report import COLUMNS, Column, markdown_table
from robostar_eval.suite import EvalSuite, generate_predictions, load_predictions


def _name_path(s: str) -> tuple[str, Path]:
    if "=" not in s:
        raise argparse.ArgumentTypeError(f"expected NAME=PATH, got {s!r}")
    name, path = s.split("=", 1)
    return name.strip(), Path(path)


def _name_value(s: str) -> tuple[str, float]:
    if "=" not in s:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {s!r}")
    name, value = s.rsplit("=", 1)
    try:
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number after '=', got {s!r}") from None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--synth", action="store_true", help="SynthSign (embedded corpus)")
    src.add_argument("--how2sign", type=Path, metavar="ROOT", help="How2Sign SMPL-X root")
    p.add_argument(
        "--split", default="test",
        help="split to score (default test); SynthSign also 'out_of_grammar': the shipped "
        "out-of-grammar set, referenced by its word-by-word corpus rendering",
    )  # fmt: skip
    p.add_argument("--stats-split", default="train", help="split for the z-normalisation stats")
    p.add_argument("--data-seed", type=int, default=0, help="SynthSign seed")
    p.add_argument("--method", type=_name_path, action="append", default=[], metavar="NAME=PATH")
    p.add_argument(
        "--tokenizer-recon", type=_name_path, action="append", default=[], metavar="NAME=TOK.pt",
        help="score a tokenizer's reconstruction of the GT",
    )  # fmt: skip
    p.add_argument(
        "--lexicon", metavar="NAME", action="append", default=[],
        help="add the lexicon-concatenation baseline as a row (SynthSign: its dictionary; "
        "How2Sign: --dictionary)",
    )  # fmt: skip
    p.add_argument("--dictionary", type=Path, help="isolated-sign dictionary folder (lexicon)")
    p.add_argument(
        "--lexicon-renderer", metavar="NAME", action="append", default=[],
        help="SynthSign only: the lexicon lookup rendered by the corpus' own renderer (a "
        "stronger reference than dictionary clips)",
    )  # fmt: skip
    p.add_argument("--backtranslator", type=Path, help="frozen back-translator directory")
    p.add_argument("--embodiment", type=_name_path, action="append", default=[],
                   metavar="NAME=JSON", help="embodiment metrics of a method row")  # fmt: skip
    p.add_argument("--higher-better", nargs="*", default=[], help="embodiment keys to maximise")
    p.add_argument(
        "--drop-constant-dims", action="store_true",
        help="leave zero-variance dimensions out of the dynamics (paper: off; SynthSign: on)",
    )  # fmt: skip
    p.add_argument("--smplx-model", type=Path, help="SMPL-X model dir (default: built-in FK)")
    p.add_argument("--max-seqs", type=int, help="score only the first N sequences")
    p.add_argument("--cache-dir", type=Path, default=Path("outputs/cache/eval"))
    p.add_argument("--synth-cache", type=Path, default=Path("outputs/cache/synthsign"))
    p.add_argument("--device", default="cpu")
    p.add_argument(
        "--guidance", type=float,
        help="decode every checkpoint method with this classifier-free guidance scale (1 = off) "
        "and --temperature / --top-k; default: each checkpoint's tuned sampling",
    )  # fmt: skip
    p.add_argument(
        "--method-guidance", type=_name_value, action="append", default=[], metavar="NAME=W",
        help="guidance scale of one --method row (e.g. 'Ours greedy=1'; same checkpoint twice "
        "under two names compares decodings)",
    )  # fmt: skip
    p.add_argument("--temperature", type=float, default=0.0, help="with --guidance (0 = argmax)")
    p.add_argument("--top-k", type=int, default=0, help="with --guidance (0 = all codes)")
    p.add_argument(
        "--no-word-recall", action="store_true",
        help="leave out the word-recall column (default: on, with the lexicon baseline's "
        "dictionary signs: SynthSign's, or --dictionary's)",
    )  # fmt: skip
    p.add_argument(
        "--product", nargs="*", metavar="NAME", default=None,
        help="these checkpoint methods (none named: all) run as the product does (the "
        "generator node's token stream: words the dictionary lacks fingerspelled in); "
        "default: the model reads the whole sentence",
    )  # fmt: skip
    p.add_argument(
        "--sign-check", nargs="*", metavar="NAME", default=None,
        help="these checkpoint methods (none named: all) run as the product does with the "
        "sign check on (generator sign_check:=true)",
    )  # fmt: skip
    p.add_argument("--workers", type=int, default=1, help="processes for the geometric metrics")
    p.add_argument(
        "--threads", type=int, default=1,
        help="torch CPU threads for generation (1: beside another CPU-bound job, more threads "
        "than free cores make generation many times slower; 0: torch's default)",
    )  # fmt: skip
    p.add_argument("--json", type=Path, default=Path("outputs/eval/results.json"))
    p.add_argument("--markdown", type=Path, help="also write the table to this file")
    p.add_argument("--details", action="store_true", help="per-sequence scores in the JSON")
    return p


def _load_split(args: argparse.Namespace, split: str):
    if args.synth:
        from robostar_data.synth import SynthSign

        corpus = SynthSign.cached(args.synth_cache, args.data_seed, progress=True)
        if split == "out_of_grammar":
            return out_of_grammar_references(corpus)
        return corpus.split(split)
    if split == "out_of_grammar":
        raise SystemExit("evaluate: the out-of-grammar set is SynthSign's (--synth)")
    from robostar_data import how2sign

    return how2sign.load_split(args.how2sign, split, on_error="skip")


def out_of_grammar_references(corpus) -> list:
    """The out-of-grammar set's sentences with their reference motion: the corpus renderer's
    word-by-word rendering of each sentence's gloss (canonical signer, names fingerspelled)."""
    from robostar_core.motion import Motion
    from robostar_eval.out_of_grammar import load_set

    data = load_set()
    return [
        Motion(
            corpus.render_gloss(s["gloss"], rng=np.random.default_rng(i)),
            fps=corpus.fps,
            text=s["text"],
            name=f"oog_{s['category']}_{i:03d}",
        )
        for i, s in enumerate(data["sentences"])
    ]


def word_recall_metric(args: argparse.Namespace):
    """The word-recall scorers on the lexicon baseline's dictionary signs, in both feature
    spaces (joint rotations: the Words column; FK joints: Words (joints)), or ``None`` (no
    dictionary: How2Sign without --dictionary)."""
    if args.no_word_recall or (not args.synth and args.dictionary is None):
        return None
    from robostar_eval.word_recall import WordRecall

    lexicon = _lexicon(args)
    return [WordRecall.from_lexicon(lexicon, space=s) for s in ("rotations", "joints")]


def _tokenizer_recon(path: Path, gt, device: str) -> list[np.ndarray]:
    from robostar_generator.tokenizer.model import MotionTokenizer

    tok = MotionTokenizer.load(path, device=device)
    out = []
    for m in tqdm(gt, desc=f"recon {path.name}"):
        tokens, L = tok.encode(m.data[None], [m.n_frames])
        out.append(tok.decode(tokens, L)[0, : m.n_frames].cpu().numpy())
    return out


def _lexicon(args: argparse.Namespace):
    """The lexicon-concatenation baseline on the corpus' dictionary (never its grammar)."""
    from robostar_baselines.lexicon import LexiconConcatenation

    if args.dictionary is not None:
        from robostar_data.dictionary import load_dictionary

        return LexiconConcatenation(load_dictionary(args.dictionary))
    if not args.synth:
        raise SystemExit("evaluate: --lexicon on How2Sign needs --dictionary DIR")
    from robostar_data.synth import SynthSign

    return LexiconConcatenation.from_synthsign(SynthSign.cached(args.synth_cache, args.data_seed))


def _named(names: list[str] | None, name: str) -> bool:
    """A per-method switch: absent (None) = off, given with no names = all, else the named."""
    return names is not None and (not names or name in names)


def embodiment_metrics(obj: dict) -> dict[str, float]:
    """Numbers of an embodiment JSON: flat ``{key: number}`` or ``{key: {"mean": m, ...}}``
    (as ``robostar_retarget.metrics.table6_rows`` writes); counts and other values are dropped.
    """
    out = {}
    for k, v in obj.items():
        if isinstance(v, dict) and isinstance(v.get("mean"), int | float):
            out[k] = float(v["mean"])
        elif isinstance(v, float) or (isinstance(v, int) and k not in ("sequences", "frames")):
            out[k] = float(v)
    return out


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    threads = torch.get_num_threads()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    try:
        return _evaluate(args)
    finally:
        torch.set_num_threads(threads)  # the caller's setting (main may run in-process)


def _evaluate(args: argparse.Namespace) -> int:
    gt = _load_split(args, args.split)[: args.max_seqs]
    stats = [m.data for m in _load_split(args, args.stats_split)]
    skeleton = None
    if args.smplx_model:
        from robostar.smplx_skeleton import SmplxSkeleton

        skeleton = SmplxSkeleton(args.smplx_model)
    bt = None
    if args.backtranslator:
        from robostar_eval.backtranslate import BackTranslator

        bt = BackTranslator.load(args.backtranslator, device=args.device)
    suite = EvalSuite(
        gt, stats_motions=stats, skeleton=skeleton, backtranslator=bt,
        cache_dir=args.cache_dir, drop_constant_dims=args.drop_constant_dims,
        workers=args.workers, progress=True, word_recall=word_recall_metric(args),
    )  # fmt: skip
    from robostar_generator.model import Sampling

    sampling = None
    if args.guidance is not None:
        sampling = Sampling(args.temperature, args.top_k, args.guidance, seed=0)
    per_method = dict(args.method_guidance)
    named = set(per_method) | set(args.product or ()) | set(args.sign_check or ())
    unknown = named - {n for n, _ in args.method}
    if unknown:
        raise SystemExit(
            f"evaluate: --method-guidance, --product or --sign-check for unknown methods "
            f"{sorted(unknown)}"
        )
    rows: dict[str, dict[str, float]] = {}
    details: dict[str, dict] = {}
    sources = [(n, p, "recon") for n, p in args.tokenizer_recon]
    sources += [(n, None, "lexicon") for n in args.lexicon]
    sources += [(n, None, "lexicon_renderer") for n in args.lexicon_renderer]
    sources += [(n, p, "method") for n, p in args.method]
    for name, path, kind in sources:
        with torch.no_grad():
            if kind == "recon":
                preds = _tokenizer_recon(path, gt, args.device)
            elif kind == "lexicon":
                lexicon = _lexicon(args)
                preds = [lexicon.generate(t).data for t in tqdm(suite.texts, desc=name)]
            elif kind == "lexicon_renderer":
                from robostar_baselines.lexicon import synthsign_renderer_lookup
                from robostar_data.synth import SynthSign

                corpus = SynthSign.cached(args.synth_cache, args.data_seed)
                render = synthsign_renderer_lookup(corpus)
                preds = [render(t).data for t in tqdm(suite.texts, desc=name)]
            elif (path / "generator.json").is_file():  # a SignGenerator checkpoint directory
                row_sampling = sampling
                if name in per_method:
                    row_sampling = Sampling(args.temperature, args.top_k, per_method[name], seed=0)
                preds = generate_predictions(
                    path, suite.texts, device=args.device, progress=True, sampling=row_sampling,
                    product=_named(args.product, name), sign_check=_named(args.sign_check, name),
                )  # fmt: skip
            else:
                preds = load_predictions(path, suite.names)
        rows[name], details[name] = suite.score(preds)
    extra: list[Column] = []
    for name, path in args.embodiment:
        metrics = embodiment_metrics(json.loads(path.read_text()))
        rows.setdefault(name, {}).update(metrics)
        known = {c.key for c in (*COLUMNS, *extra)}
        for k in metrics:
            if k not in known:
                better = "max" if k in args.higher_better or k.endswith("_max") else "min"
                extra.append(Column(k, k, better, digits=3))
    gt_row = suite.gt_row()
    table = markdown_table(rows, gt=gt_row, extra=tuple(extra))
    print(table)
    out = {
        "split": args.split,
        "source": "synthsign" if args.synth else str(args.how2sign),
        "n_sequences": len(gt),
        "gt": gt_row,
        "methods": rows,
        "dynamics_reference": {
            "tau": suite.reference.tau,
            "gt_mean_magnitude": suite.reference.gt_mean_magnitude,
            "dims_used": layout.DIM if suite.reference.dims is None
            else int(suite.reference.dims.sum()),
        },
        "table_markdown": table,
    }  # fmt: skip
    if args.details:
        out["details"] = details
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(out, indent=2))
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(table + "\n")
    print(f"wrote {args.json}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
