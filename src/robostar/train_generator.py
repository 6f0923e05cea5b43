#!/usr/bin/env python
"""Train the next-scale sign generator (paper sec. 3.2, appendix A.1-A.3).

Examples:
    # embedded default: pretrained MiniLM encoder + small decoder, on SynthSign
    robostar train-generator --tokenizer outputs/tok_fsq/best.pt --out outputs/gen
    # the paper's backbone from a local checkpoint, on How2Sign, 8 GPUs, effective batch 192
    torchrun --nproc_per_node=8 -m robostar.train_generator --backbone hf \
        --backbone-path /models/mt5-large --source how2sign --root /data/how2sign \
        --tokenizer outputs/tok_h2s/best.pt --batch-size 24 --out outputs/gen_h2s
    # ablations: --divisors 1 (single scale), --no-sc / --no-gcc, --no-retrieval

Writes OUT/log.jsonl (losses, evaluations), OUT/last.pt (resumable: run the same command
again to continue), OUT/best/ (a SignGenerator checkpoint: ``SignGenerator.load(OUT/best)``),
OUT/summary.json (validation and test metrics of the best checkpoint) and OUT/curves.png.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import torch

from robostar_generator.model import BackboneConfig, GeneratorConfig, Objective, SignGenerator
from robostar_generator.model.retrieval import build_from_motions
from robostar_training import (
    GeneratorTrainConfig,
    Trainer,
    load_examples,
    save_examples,
    tokenize_motions,
    validate,
)
from robostar_training import distributed as dist_utils


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--tokenizer", type=Path, required=True, help="MotionTokenizer checkpoint")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    d = p.add_argument_group("data")
    d.add_argument("--source", choices=("synthsign", "how2sign"), default="synthsign")
    d.add_argument("--root", type=Path, help="How2Sign root (source how2sign)")
    d.add_argument("--seed-corpus", type=int, default=0, help="SynthSign corpus seed")
    d.add_argument("--n-sentences", type=int, help="SynthSign corpus size (default: its own)")
    d.add_argument("--cache-dir", type=Path, default=Path("outputs/cache/synthsign"))
    d.add_argument("--max-train", type=int, help="use only the first N training clips")
    d.add_argument(
        "--augment-seeds", type=int, nargs="*", default=[],
        help="SynthSign: add the sentences of these other corpus seeds to training (same signs, "
        "new sentences and signers; the base corpus' held-out sentences excluded)",
    )  # fmt: skip
    d.add_argument(
        "--augment-word-lists", type=int, default=0, metavar="N",
        help="SynthSign: add N word lists to training (2-8 signable words in random order, "
        "rendered word by word: sentences the grammar never produces; the out-of-grammar "
        "evaluation set excluded)",
    )  # fmt: skip
    d.add_argument("--word-list-seed", type=int, default=0, help="seed of the word-list draw")
    d.add_argument("--test-split", default="test", help="split scored at the end ('' = none)")
    m = p.add_argument_group("model")
    m.add_argument("--backbone", choices=("minilm", "scratch", "hf"), default="minilm")
    m.add_argument("--backbone-path", help="local checkpoint dir (hf; optional for minilm)")
    m.add_argument("--max-prompt", type=int, help="prompt limit [backbone tokens]")
    m.add_argument(
        "--freeze-backbone",
        action="store_true",
        help="keep the pretrained minilm encoder fixed (not trained, not saved: "
        "reloaded from its wheel); the embedded default does this",
    )
    m.add_argument("--divisors", type=int, nargs="+", default=[8, 4, 2, 1])
    m.add_argument("--d-model", type=int, default=256)
    m.add_argument("--layers", type=int, default=4)
    m.add_argument("--heads", type=int, default=4)
    m.add_argument("--d-ff", type=int, default=1024)
    m.add_argument("--dropout", type=float, default=0.1)
    m.add_argument("--max-tokens", type=int, default=100, help="length classes (paper 100)")
    m.add_argument("--no-sc", action="store_true", help="disable self-conditioning")
    m.add_argument("--no-gcc", action="store_true", help="disable generic context corruption")
    m.add_argument("--no-retrieval", action="store_true", help="disable sign retrieval cues")
    m.add_argument(
        "--dictionary", type=Path, default=None,
        help="isolated-sign dictionary folder ({word}/{clip}.npz, data (T, 133) + fps) the "
        "retrieval cues come from (default: SynthSign's own; How2Sign needs one for cues)",
    )  # fmt: skip
    m.add_argument("--retrieval-k", type=int, default=3, help="cues per sentence (paper 3)")
    m.add_argument(
        "--retrieval-tokens", type=int, default=10,
        help="codes per part and cue (paper 10; 0 = each prototype's own length)",
    )  # fmt: skip
    m.add_argument(
        "--relative-time", action="store_true",
        help="relative-time embedding on decoder inputs and cue tokens (extension)",
    )  # fmt: skip
    m.add_argument(
        "--retrieval-memory",
        action="store_true",
        help="cues as motion-token memory of the decoder instead of prompt text (extension)",
    )
    m.add_argument(
        "--trim-prototypes",
        type=float,
        metavar="FRACTION",
        help="cut the rest off each prototype clip before encoding (trim_rest threshold)",
    )
    m.add_argument(
        "--uncond-prob",
        type=float,
        default=0.0,
        help="train with empty prompts at this rate (classifier-free guidance)",
    )
    m.add_argument(
        "--schedule-scale",
        type=float,
        default=1.0,
        help="multiply the SC/GCC warm-up and ramp lengths (short runs: e.g. 0.1)",
    )
    o = p.add_argument_group("optimisation")
    o.add_argument("--max-updates", type=int, default=100_000)
    o.add_argument("--batch-size", type=int, default=32, help="per process")
    o.add_argument("--grad-accum", type=int, default=1)
    o.add_argument("--lr-backbone", type=float, default=2e-5)
    o.add_argument("--lr-new", type=float, default=1e-4)
    o.add_argument("--lr-schedule", choices=("constant", "cosine"), default="constant")
    o.add_argument("--warmup", type=int, default=0, help="linear lr warm-up [updates]")
    o.add_argument("--ckpt-every", type=int, default=0, help="updates between last.pt saves")
    o.add_argument("--eval-every", type=int, default=500)
    o.add_argument("--patience", type=int, default=10)
    o.add_argument("--val-metric", choices=("dtw_jpe", "loss"), default="dtw_jpe")
    o.add_argument("--val-max", type=int, default=64, help="validation sentences scored")
    o.add_argument("--seed", type=int, default=0)
    o.add_argument("--no-bf16", action="store_true")
    o.add_argument("--no-resume", action="store_true")
    o.add_argument(
        "--init-from",
        type=Path,
        metavar="CKPT",
        help="warm start: the network weights of this SignGenerator checkpoint (same architecture"
        " as the model flags build; a fresh optimizer and lr schedule; ignored when OUT/last.pt"
        " resumes a run)",
    )
    o.add_argument(
        "--schedule-offset", type=int, default=0, metavar="N",
        help="updates added to the step the self-conditioning / context-corruption ramps see: with"
        " --init-from a checkpoint trained for N updates, N continues them at the strength they"
        " had reached (0: they restart)",
    )  # fmt: skip
    o.add_argument("--threads", type=int, help="torch CPU threads")
    o.add_argument(
        "--eval-only",
        action="store_true",
        help="skip training: score OUT/best on the validation and test splits",
    )
    return p


def model_config(
    args: argparse.Namespace, vocab_sizes: dict[str, int], fps: float
) -> GeneratorConfig:
    """The network's architecture from the command line."""
    return GeneratorConfig(
        divisors=tuple(args.divisors),
        vocab_sizes=dict(vocab_sizes),
        d_model=args.d_model,
        n_layers=args.layers,
        n_heads=args.heads,
        d_ff=args.d_ff,
        dropout=args.dropout,
        max_tokens=args.max_tokens,
        retrieval=not args.no_retrieval,
        retrieval_top_k=args.retrieval_k,
        retrieval_tokens=args.retrieval_tokens,
        relative_time=args.relative_time,
        retrieval_memory=args.retrieval_memory,
        fps=fps,
        backbone=BackboneConfig(
            kind=args.backbone,
            path=args.backbone_path,
            max_length=args.max_prompt,
            frozen=args.freeze_backbone,
        ),
    )


def training_objective(args: argparse.Namespace) -> Objective:
    """What the network is trained with: SC / GCC switches and their schedules (scaled by
    ``--schedule-scale``), prompt dropout for guidance; the paper's loss weights."""
    return Objective(
        self_conditioning=not args.no_sc,
        context_corruption=not args.no_gcc,
        uncond_prob=args.uncond_prob,
    ).with_schedule_scale(args.schedule_scale)


def load_split(args, split: str, tokenizer, divisors):
    """Tokenised examples of a split (cached under OUT/tokens_<split>.pt) and raw motions."""
    from robostar_data.datasets import DataSpec, load_motions

    spec = DataSpec(args.source, args.root, args.seed_corpus, args.n_sentences, args.cache_dir)
    motions = load_motions(spec, split, fps=tokenizer.config.fps, progress=True)
    if split == "train" and args.max_train:
        motions = motions[: args.max_train]
    tag = ""
    if split == "train" and args.augment_seeds and args.source == "synthsign":
        from robostar_data.synth import SynthSign
        from robostar_data.synth.augment import augmentation_motions

        kw = {} if args.n_sentences is None else {"n_sentences": args.n_sentences}
        base = SynthSign(args.seed_corpus, **kw)
        extra, _ = augmentation_motions(base, args.augment_seeds, cache_dir=args.cache_dir)
        motions = list(motions) + extra
        tag = "_aug" + "-".join(map(str, args.augment_seeds))
    if split == "train" and args.augment_word_lists and args.source == "synthsign":
        extra = training_word_lists(args)
        motions = list(motions) + extra
        tag += f"_words{args.augment_word_lists}s{args.word_list_seed}"
    cache = args.out / f"tokens_{split}_{'-'.join(map(str, divisors))}_{len(motions)}{tag}.pt"
    if cache.is_file():
        return load_examples(cache), motions
    examples = tokenize_motions(motions, tokenizer, divisors, max_tokens=args.max_tokens)
    if dist_utils.is_main():
        save_examples(examples, cache)
    return examples, motions


def training_word_lists(args) -> list:
    """The ``--augment-word-lists`` motions (the out-of-grammar evaluation set excluded)."""
    from robostar_data.synth import SynthSign
    from robostar_data.synth.word_lists import word_list_motions
    from robostar_eval.out_of_grammar import load_set

    kw = {} if args.n_sentences is None else {"n_sentences": args.n_sentences}
    base = SynthSign.cached(args.cache_dir, args.seed_corpus, **kw)
    held = [s["text"] for s in load_set()["sentences"]]
    return word_list_motions(
        base, args.augment_word_lists, seed=args.word_list_seed, exclude=held, progress=True
    )


def build_retriever(args, tokenizer):
    """The sign retriever of the cues: from ``--dictionary`` (any corpus), else SynthSign's own
    dictionary; ``None`` (no cues) with ``--no-retrieval`` or How2Sign without a dictionary."""
    if args.no_retrieval:
        return None
    if args.dictionary is not None:
        from robostar_data.dictionary import load_dictionary

        skipped: list[tuple[str, str]] = []
        entries = load_dictionary(args.dictionary, on_error="skip", skipped=skipped)
        for path, why in skipped:
            print(f"dictionary: skipped {path}: {why}", file=sys.stderr)
    elif args.source == "synthsign":
        from robostar_data.synth import SynthSign

        kw = {} if args.n_sentences is None else {"n_sentences": args.n_sentences}
        entries = SynthSign.cached(args.cache_dir, args.seed_corpus, **kw).dictionary()
    else:
        print("no --dictionary: training without retrieval cues", file=sys.stderr)
        return None
    return build_from_motions(
        entries,
        tokenizer,
        trim_fraction=args.trim_prototypes,
        top_k=args.retrieval_k,
        tokens_per_part=args.retrieval_tokens,
    )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    if args.threads:
        torch.set_num_threads(args.threads)
    from robostar_generator.tokenizer import MotionTokenizer

    info = dist_utils.setup_distributed()
    args.out.mkdir(parents=True, exist_ok=True)
    tokenizer = MotionTokenizer.load(args.tokenizer, device=info.device)
    cfg = model_config(args, tokenizer.vocab_sizes, tokenizer.config.fps)
    train_set, _ = load_split(args, "train", tokenizer, cfg.divisors)
    val, val_motions = load_split(args, "val", tokenizer, cfg.divisors)
    result = {"best": None, "step": None, "stopped": None}
    if not args.eval_only:
        result = train(
            args, cfg, tokenizer, train_set, val, val_references=[m.data for m in val_motions]
        )
    if dist_utils.is_main() and (args.out / "best").is_dir():
        best = SignGenerator.load(args.out / "best", device=info.device)
        n = args.val_max
        summary = {
            "best_metric": result["best"],
            "updates": result["step"],
            "stopped_early": result["stopped"],
            "val": validate(best, val[:n], references=[m.data for m in val_motions[:n]]).details,
        }
        if args.test_split:
            test, test_motions = load_split(args, args.test_split, tokenizer, cfg.divisors)
            refs = [m.data for m in test_motions[:n]]
            summary["test"] = validate(best, test[:n], references=refs).details
        (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
        if (args.out / "log.jsonl").is_file():
            from robostar.plots import plot_training_curves

            plot_training_curves(args.out / "log.jsonl", args.out / "curves.png")
        print(json.dumps(summary, indent=1))
    dist_utils.cleanup()
    return 0


def warm_start(generator: SignGenerator, checkpoint: Path) -> dict:
    """Copy the network weights of the SignGenerator at ``checkpoint`` into ``generator``.

    The architecture must be the one the model flags built (a named error otherwise); the
    frozen backbone's weights come from its wheel in both. Returns the provenance record of the
    start point (path, weights sha256 and that checkpoint's own provenance).
    """
    from robostar_generator.tokenizer.model import sha256_file

    start = SignGenerator.load(checkpoint)
    try:
        generator.network.load_state_dict(start.network.state_dict(), strict=True)
    except RuntimeError as exc:
        raise SystemExit(f"--init-from {checkpoint}: not this architecture: {exc}") from None
    weights = Path(checkpoint) / "weights.pt"
    return {
        "path": str(checkpoint),
        "weights_sha256": sha256_file(weights) if weights.is_file() else None,
        "provenance": dict(getattr(start, "provenance", {}) or {}),
    }


def train(args, cfg, tokenizer, train_set, val, val_references=None) -> dict:
    torch.manual_seed(args.seed)
    generator = SignGenerator.build(
        cfg, tokenizer, build_retriever(args, tokenizer), objective=training_objective(args)
    )
    init = warm_start(generator, args.init_from) if args.init_from else None
    from robostar_data.datasets import DataSpec, data_fingerprint
    from robostar_generator.tokenizer.model import sha256_file
    from robostar_training.provenance import run_record

    spec = DataSpec(args.source, args.root, args.seed_corpus, args.n_sentences, args.cache_dir)
    generator.provenance = {
        "data_fingerprint": data_fingerprint(spec),
        "tokenizer_sha256": sha256_file(args.tokenizer),
        "source": args.source,
    } | run_record()
    if init is not None:
        generator.provenance["init_from"] = init
    if args.augment_seeds and args.source == "synthsign":
        from robostar_data.synth import SynthSign

        generator.provenance["augment_fingerprints"] = {
            f"synthsign{k}": SynthSign(k).fingerprint() for k in args.augment_seeds
        }
    if args.augment_word_lists and args.source == "synthsign":
        from robostar_data.synth import SynthSign
        from robostar_data.synth.word_lists import word_lists_fingerprint

        kw = {} if args.n_sentences is None else {"n_sentences": args.n_sentences}
        base = SynthSign.cached(args.cache_dir, args.seed_corpus, **kw)
        generator.provenance["word_lists"] = {
            "n": args.augment_word_lists,
            "seed": args.word_list_seed,
            "fingerprint": word_lists_fingerprint(training_word_lists(args), base),
        }
    tc = GeneratorTrainConfig(
        out_dir=str(args.out),
        max_updates=args.max_updates,
        batch_size=args.batch_size,
        grad_accum=args.grad_accum,
        lr_backbone=args.lr_backbone,
        lr_new=args.lr_new,
        eval_every=args.eval_every,
        patience=args.patience,
        val_metric=args.val_metric,
        val_max=args.val_max,
        seed=args.seed,
        amp=not args.no_bf16,
        resume=not args.no_resume,
        lr_schedule=args.lr_schedule,
        warmup_updates=args.warmup,
        ckpt_every=args.ckpt_every,
        schedule_offset=args.schedule_offset,
    )
    return Trainer(generator, train_set, val, tc, val_references=val_references).fit()


if __name__ == "__main__":
    sys.exit(main())
