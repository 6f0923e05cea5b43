#!/usr/bin/env python
"""Train and evaluate the paper's ablation variants and the baselines; write the report.

Examples:
    # the whole study on a tiny subset (a few minutes on 2 CPU cores)
    robostar ablate --quick --out runs/ablate_quick --report runs/ablate_quick/report

    # the reported study (resumable: rerunning skips finished variant/seed pairs and continues
    # the variant it was training); today's recipe, the embedded default's FSQ tokenizer
    nice -n 19 robostar ablate --out runs/ablations --report docs/ablations --threads 1 \
        --tokenizer fsq=default --tokenizer vq=outputs/tok_vq/final.pt --augment-seeds 1 2 3 4 5 6

    # only some variants
    robostar ablate --variants ours single_scale progressive

The study, its variants and the report live in :mod:`robostar_baselines`.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from robostar_baselines import (
    VARIANTS,
    Study,
    StudyConfig,
    load_dir_corpus,
    load_synth_corpus,
    write_report,
)

QUICK_CORPUS = {"n_sentences": 400, "max_seconds": 3.5, "instances_per_word": 2}


def _tokenizer_arg(value: str) -> tuple[str, str]:
    kind, sep, path = value.partition("=")
    if not sep or kind not in ("fsq", "vq") or not path:
        raise argparse.ArgumentTypeError(f"{value!r}: expected fsq=PATH or vq=PATH")
    return kind, path


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="tiny subset and budget (tests use it)")
    ap.add_argument("--out", default="runs/ablations", help="checkpoints, logs, results.jsonl")
    ap.add_argument("--report", default="docs/ablations", help="report directory (report.md)")
    ap.add_argument("--data", default=None, help="How2Sign-layout directory (default: SynthSign)")
    ap.add_argument("--corpus-seed", type=int, default=0, help="SynthSign corpus seed")
    ap.add_argument("--sentences", type=int, default=None, help="SynthSign sentences (all splits)")
    ap.add_argument("--max-seconds", type=float, default=None, help="SynthSign max duration [s]")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="training seeds")
    ap.add_argument(
        "--variants",
        nargs="+",
        default=[v.name for v in VARIANTS],
        choices=[v.name for v in VARIANTS],
        help="variants to run (default: all)",
    )
    ap.add_argument("--n-train", type=int, default=None, help="training clips (first n)")
    ap.add_argument("--n-test", type=int, default=None, help="test clips (first n)")
    ap.add_argument("--updates", type=int, default=None, help="generator/baseline updates")
    ap.add_argument("--tokenizer-updates", type=int, default=None, help="tokenizer updates")
    ap.add_argument("--batch-size", type=int, default=None, help="examples per update")
    ap.add_argument("--lr", type=float, default=None, help="learning rate of the new modules")
    ap.add_argument(
        "--tokenizer", type=_tokenizer_arg, action="append", default=[], metavar="KIND=PATH",
        help="use this trained tokenizer for KIND (fsq / vq) instead of training one; "
        "fsq=default: the embedded default's tokenizer",
    )  # fmt: skip
    ap.add_argument(
        "--augment-seeds", type=int, nargs="*", default=[],
        help="add the training sentences of these SynthSign seeds (the default's recipe: 1-6)",
    )  # fmt: skip
    ap.add_argument(
        "--cache-dir", default="outputs/cache/synthsign", help="SynthSign npz cache ('' = none)"
    )
    ap.add_argument("--guidance", type=float, default=None, help="evaluation guidance scale")
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    ap.add_argument(
        "--back-translator",
        default="default",
        help="frozen back-translator directory for the BLEU columns; 'default' = the embedded "
        "one (robostar_generator/assets/default/backtranslator), 'none' = no BLEU",
    )
    ap.add_argument("--notes", default=None, help="Markdown file appended to the report")
    ap.add_argument("--history", default=None, help="Markdown file: the older studies' section")
    ap.add_argument(
        "--report-only", action="store_true",
        help="train nothing: write the report from the rows already in OUT/results.jsonl",
    )  # fmt: skip
    ap.add_argument("--no-progress", action="store_true", help="hide progress bars")
    return ap.parse_args(argv)


def resolve_back_translator(value: str) -> str | None:
    """'none' -> None; 'default' -> the verified embedded back-translator; else the path."""
    if value.lower() == "none":
        return None
    from robostar_generator.assets import resolve

    path = resolve(value, "backtranslator")
    if not path.is_dir():
        raise SystemExit(f"--back-translator {value}: no such directory")
    return str(path)


def tokenizer_description(config: StudyConfig, given: dict[str, str]) -> str:
    """What the report says about the two tokenizers (no path of this machine)."""
    sha = config.budget()["tokenizers"]
    parts = [
        f"{kind}: {'the embedded default' if given[kind] == 'default' else given[kind]} "
        f"(sha256 {sha[kind]}...)"
        for kind in sorted(config.tokenizers)
    ]
    if len(config.tokenizers) < 2:
        parts.append(
            f"trained here: {config.tokenizer_updates} updates x batch {config.tokenizer_batch}, "
            f"width {config.tokenizer_width}, depth {config.tokenizer_depth}"
        )
    return "; ".join(parts) + "; 4x compression, FSQ (4,4,6)/(4,6,8) vs EMA VQ at the same sizes"


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    over = {
        k: v
        for k, v in {
            "n_train": args.n_train,
            "n_test": args.n_test,
            "updates": args.updates,
            "tokenizer_updates": args.tokenizer_updates,
            "batch_size": args.batch_size,
            "lr": args.lr,
            "guidance": args.guidance,
        }.items()
        if v is not None
    }
    reduced = dict(over)
    if args.tokenizer:
        from robostar_generator.assets import resolve

        default_tokenizer = str(resolve("default", "generator") / "tokenizer.pt")
        over["tokenizers"] = {
            kind: default_tokenizer if path == "default" else path for kind, path in args.tokenizer
        }
    over["back_translator"] = resolve_back_translator(args.back_translator)
    over |= {
        "out_dir": args.out,
        "report_dir": args.report,
        "seeds": tuple(args.seeds),
        "variants": tuple(args.variants),
        "progress": not args.no_progress,
    }
    config = StudyConfig.quick(**over) if args.quick else StudyConfig(**over)
    if args.data:
        corpus = load_dir_corpus(args.data)
        corpus_desc = f"How2Sign-layout directory {args.data}"
    else:
        # Full mode: SynthSign's own defaults, i.e. the corpus the embedded back-translator was
        # trained on, so its test sentences are unseen by the judge of the BLEU columns.
        kw: dict = dict(QUICK_CORPUS) if args.quick else {"full_dictionary": True}
        if args.sentences is not None:
            kw["n_sentences"] = args.sentences
        if args.max_seconds is not None:
            kw["max_seconds"] = args.max_seconds
        corpus = load_synth_corpus(
            args.corpus_seed,
            n_train=config.n_train,
            n_test=config.n_test,
            augment_seeds=tuple(args.augment_seeds),
            cache_dir=args.cache_dir or None,
            **kw,
        )
        corpus_desc = f"SynthSign(seed={args.corpus_seed}, {kw})"
    study = Study(config, corpus)
    bt_desc = "not scored (--back-translator none)"
    if config.back_translator:
        where = args.back_translator
        if where == "default":
            where = "embedded in robostar_generator/assets/default/backtranslator"
        sha = config.budget()["back_translator"]
        bt_desc = f"BLEU-1/4 by the frozen back-translator {where} (weights sha256 {sha}...)"
    rows = study.store.rows() if args.report_only else study.run()
    c = study.corpus
    size = config.sizes
    setup = {
        "mode": ("quick" if args.quick else "full")
        + (f" with overrides {reduced}" if reduced else ""),
        "data": f"{corpus_desc}: {len(c.train)} train / {len(c.test)} test clips "
        f"(<= {config.max_frames} frames), {len(c.dictionary)} dictionary words",
        "seeds": list(config.seeds),
        "shared budget": f"{config.updates} updates x batch {config.batch_size}, AdamW lr "
        f"{config.lr} ({config.lr_schedule}, {config.warmup_updates} warm-up updates; "
        f"backbone {config.lr_backbone}), dropout {config.dropout}, SC/GCC schedules x "
        f"{config.updates}/{config.schedule_budget}",
        "tokenizers": tokenizer_description(config, dict(args.tokenizer)),
        "recipe": f"cues: K={config.retrieval_k}, {config.retrieval_tokens or 'native'} tokens, "
        f"memory={config.retrieval_memory}, relative time={config.relative_time}, trimmed "
        f"{config.trim_prototypes}; prompt dropout {config.uncond_prob}, evaluated at guidance "
        f"{config.guidance}",
        "backbones": (
            f"frozen={config.freeze_backbone} {config.backbone} text encoder; "
            if config.backbone != "scratch"
            else "from-scratch byte-level encoder; "
        )
        + f"decoders small {vars(size['small'])}, large {vars(size['large'])}",
        "back-translation": bt_desc,
        "results store": str(study.store.path),
    }
    notes = Path(args.notes).read_text() if args.notes else ""
    history = Path(args.history).read_text() if args.history else ""
    command = "python " + " ".join(shlex.quote(a) for a in [sys.argv[0], *(argv or sys.argv[1:])])
    path = write_report(
        rows, config.report_dir, setup=setup, command=command, notes=notes, history=history
    )
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
