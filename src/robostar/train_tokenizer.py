#!/usr/bin/env python
"""Train the part-wise motion tokenizer (FSQ or the VQ-VAE variant).

Examples:
    robostar train-tokenizer --out outputs/tok_fsq --epochs 30
    robostar train-tokenizer --out outputs/tok_vq --quantizer vq
    robostar train-tokenizer --paper --out outputs/tok_paper --epochs 500   # paper size
    torchrun --nproc_per_node=8 -m robostar.train_tokenizer --paper --source how2sign \\
        --root /data/how2sign --out outputs/tok_h2s

Writes ``OUT/last.pt`` (resumable) and ``OUT/best.pt`` (lowest validation normalised MAE),
both loadable with ``MotionTokenizer.load``, and ``OUT/history.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robostar_data.datasets import (
    SOURCES,
    DataSpec,
    arrays,
    data_fingerprint,
    load_motions,
)
from robostar_generator.tokenizer.config import TokenizerConfig
from robostar_generator.tokenizer.objective import TokenizerObjective
from robostar_training import distributed
from robostar_training.provenance import run_record
from robostar_training.tokenizer import TokenizerTrainConfig, train_tokenizer


def _optional_path(value: str) -> Path | None:
    return Path(value) if value else None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="output folder (checkpoints, history)")
    g = p.add_argument_group("data")
    g.add_argument("--source", choices=SOURCES, default="synthsign")
    g.add_argument("--root", type=Path, help="How2Sign root (how2sign) or snapshot .npz (npz)")
    g.add_argument("--seed-corpus", type=int, default=0, help="SynthSign corpus seed")
    g.add_argument("--n-sentences", type=int, help="SynthSign corpus size (default: its own)")
    g.add_argument(
        "--cache-dir",
        type=_optional_path,
        default=Path("outputs/cache/synthsign"),
        help="SynthSign npz cache folder ('' = no cache)",
    )
    g.add_argument("--train-split", default="train")
    g.add_argument("--val-split", default="val")
    g.add_argument("--max-train", type=int, help="use only the first N training clips")
    m = p.add_argument_group("model")
    m.add_argument("--paper", action="store_true", help="paper size (width/latent 512)")
    m.add_argument("--quantizer", choices=("fsq", "vq"), default="fsq")
    m.add_argument("--width", type=int, help="conv channels (default 128; paper 512)")
    m.add_argument("--latent-dim", type=int, help="latent C (default 128; paper 512)")
    m.add_argument("--depth", type=int, help="residual blocks per stage (default 3)")
    m.add_argument("--dilation-growth", type=int, help="residual dilation growth (default 3)")
    m.add_argument(
        "--causal-decoder",
        action="store_true",
        help="decoder residual stacks see only the past: 3 finest tokens of lookahead",
    )
    m.add_argument(
        "--hold-gate",
        action="store_true",
        help="decoder output through the hold recurrence: still holds stay still (adds no"
        " lookahead; with --init-from it is added to the checkpoint's decoder)",
    )
    m.add_argument("--velocity-weight", type=float, help="frame-difference loss weight (0)")
    m.add_argument(
        "--velocity-loss",
        choices=("smooth_l1", "l1"),
        help="frame-difference loss (default smooth_l1)",
    )
    m.add_argument(
        "--hold-weight",
        type=float,
        help="weight of an L1 penalty on the reconstruction's motion where the target holds"
        " still (0)",
    )
    m.add_argument(
        "--speed-weight",
        type=float,
        help="weight of an L1 loss on the difference of reconstruction and target speed (0)",
    )
    m.add_argument(
        "--hold-threshold",
        type=float,
        help="a target frame pair holds still below this RMS difference [normalised units] (0.005)",
    )
    m.add_argument("--fps", type=float, default=24.0, help="training frame rate [frames/s]")
    t = p.add_argument_group("optimisation")
    t.add_argument("--epochs", type=int, default=20)
    t.add_argument(
        "--max-updates", "--max-steps", dest="max_updates", type=int,
        help="stop after this many optimizer updates (all epochs together)",
    )  # fmt: skip
    t.add_argument("--batch-size", type=int, default=32, help="per process")
    t.add_argument("--lr", type=float, default=2e-4)
    t.add_argument("--lr-schedule", choices=("constant", "cosine"), default="constant")
    t.add_argument(
        "--warmup-updates", "--warmup-steps", dest="warmup_updates", type=int, default=0,
        help="linear lr warm-up [updates]",
    )  # fmt: skip
    t.add_argument("--weight-decay", type=float, default=0.0)
    t.add_argument("--grad-clip", type=float, default=1.0)
    t.add_argument(
        "--crop-frames",
        type=int,
        default=64,
        help="random training window [frames]; 0 = whole sequences",
    )
    t.add_argument("--ckpt-every", type=int, default=200, help="steps between last.pt saves")
    t.add_argument(
        "--eval-every-epochs", "--val-every", dest="eval_every_epochs", type=int, default=1,
        help="epochs between validations (0 = never)",
    )  # fmt: skip
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--no-bf16", action="store_true", help="disable bf16 autocast on CUDA")
    t.add_argument("--no-resume", action="store_true", help="ignore an existing OUT/last.pt")
    t.add_argument(
        "--init-from",
        metavar="CKPT",
        help="warm start from this tokenizer checkpoint (its architecture, weights and"
        " normalisation; the loss flags here apply)",
    )
    t.add_argument(
        "--decoder-only",
        action="store_true",
        help="train the decoders only: every clip keeps its tokens, so generators trained on"
        " them stay valid (FSQ)",
    )
    t.add_argument("--device", help="cpu / cuda / cuda:N (default: auto)")
    t.add_argument("--threads", type=int, help="torch CPU threads")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    overrides = {
        k: v
        for k, v in {
            "width": args.width,
            "latent_dim": args.latent_dim,
            "depth": args.depth,
            "dilation_growth": args.dilation_growth,
            "causal_decoder": args.causal_decoder or None,
            "hold_gate": args.hold_gate or None,
        }.items()
        if v is not None
    }
    base = TokenizerConfig.paper if args.paper else TokenizerConfig
    spec = DataSpec(args.source, args.root, args.seed_corpus, args.n_sentences, args.cache_dir)
    model_config = base(
        quantizer=args.quantizer,
        fps=args.fps,
        extra={
            "source": args.source,
            "corpus_seed": args.seed_corpus,
            "split": args.train_split,
            "data_fingerprint": data_fingerprint(spec),
        }
        | run_record(),
        **overrides,
    )
    objective = TokenizerObjective(
        **{
            k: v
            for k, v in {
                "velocity_weight": args.velocity_weight,
                "velocity_loss": args.velocity_loss,
                "hold_weight": args.hold_weight,
                "hold_threshold": args.hold_threshold,
                "speed_weight": args.speed_weight,
            }.items()
            if v is not None
        }
    )
    train_config = TokenizerTrainConfig(
        epochs=args.epochs,
        max_updates=args.max_updates,
        batch_size=args.batch_size,
        lr=args.lr,
        weight_decay=args.weight_decay,
        grad_clip=args.grad_clip,
        crop_frames=args.crop_frames or None,
        seed=args.seed,
        amp=not args.no_bf16,
        eval_every_epochs=args.eval_every_epochs,
        ckpt_every=args.ckpt_every,
        lr_schedule=args.lr_schedule,
        warmup_updates=args.warmup_updates,
        init_from=args.init_from,
        decoder_only=args.decoder_only,
    )
    info = distributed.setup_distributed(device=args.device)
    # rank 0 renders / caches the corpus first so the other ranks read the cache
    if info.is_main:
        train = load_motions(spec, args.train_split, fps=args.fps, progress=True)
    distributed.barrier()
    if not info.is_main:
        train = load_motions(spec, args.train_split, fps=args.fps)
    val = load_motions(spec, args.val_split, fps=args.fps) if args.val_split else []
    train_arrays = arrays(train)[: args.max_train]

    def log(entry: dict[str, float]) -> None:
        keys = ("epoch", "loss", "val_norm_mae", "val_norm_rmse")
        print(json.dumps({k: round(entry[k], 5) for k in keys if k in entry}), flush=True)

    res = train_tokenizer(
        train_arrays,
        arrays(val),
        model_config=model_config,
        train_config=train_config,
        objective=objective,
        out_dir=args.out,
        resume=not args.no_resume,
        device=args.device,
        on_log=log,
    )
    if distributed.is_main():
        (args.out / "history.json").write_text(json.dumps(res.history, indent=1))
        print(json.dumps({"best": str(res.best_checkpoint), "sha256": res.sha256}))
    distributed.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
