"""Training of the Hybrid FSQ-T5 back-translator (paper A.5).

The back-translator is trained on the training split, the checkpoint with the best validation
corpus BLEU-4 is kept, and it is then frozen for every comparison
(:class:`robostar_eval.backtranslate.BackTranslator`). Generated motions are linearly
resampled to their reference length before back-translation only.

Checkpoint directory layout::

    out_dir/best/backtranslator.pt     config, weights, validation history
    out_dir/best/motion_tokenizer.pt   a copy of the frozen motion tokenizer
    out_dir/best/text_tokenizer/       the text tokenizer (save_pretrained)
    out_dir/last/...                   the same, after the latest epoch

CLI (tqdm progress, writes checkpoints)::

    python -m robostar_training.backtranslator --tokenizer TOK.pt --synth --out runs/bt
"""

from __future__ import annotations

import argparse
import json
import math
import random
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from robostar_eval.backtranslate import BackTranslator, collate_features
from robostar_eval.backtranslator import BackTranslatorConfig, HybridFSQT5
from robostar_eval.bleu import corpus_bleu
from robostar_eval.bt_features import extract_features
from robostar_eval.exceptions import InvalidInputError
from robostar_eval.text import (
    SentenceEncoder,
    content_vocabulary,
    content_words,
    load_text_tokenizer,
)
from robostar_generator.tokenizer.model import MotionTokenizer
from robostar_training.checkpoint import load_state, save_state
from robostar_training.log import CurveLog, progress
from robostar_training.schedule import apply_lr, lr_factor

__all__ = ["BTTrainConfig", "BTTrainResult", "BackTranslator", "train_backtranslator"]


@dataclass
class BTTrainConfig:
    """Optimisation settings of the back-translator."""

    epochs: int = 30
    batch_size: int = 32
    lr: float = 5e-4  # AdamW; ~1e-4 suits a pretrained Flan-T5
    weight_decay: float = 0.01
    grad_clip: float = 1.0
    warmup_updates: int = 100
    patience: int = 8  # epochs without a better validation BLEU-4 before stopping
    val_max: int | None = 500  # validation sentences decoded per epoch (None = all)
    seed: int = 0
    progress: bool = True
    resume: bool = True  # continue from ``out_dir/resume.pt`` (written after every epoch)


@dataclass
class BTTrainResult:
    """Outcome of :func:`train_backtranslator`."""

    backtranslator: BackTranslator  # the best (by validation BLEU-4) model, frozen
    best_bleu4: float
    best_epoch: int
    history: list[dict] = field(default_factory=list)


def _encode_texts(text_tok, texts: Sequence[str]) -> torch.Tensor:
    enc = text_tok(list(texts), padding=True, truncation=True, max_length=128, return_tensors="pt")
    labels = enc["input_ids"].clone()
    labels[enc["attention_mask"] == 0] = -100
    return labels


def train_backtranslator(
    train: Sequence[tuple[np.ndarray, str]],
    val: Sequence[tuple[np.ndarray, str]],
    *,
    tokenizer: MotionTokenizer,
    config: BackTranslatorConfig | None = None,
    train_config: BTTrainConfig | None = None,
    out_dir: str | Path | None = None,
    provenance: dict | None = None,
    sentence_encoder: SentenceEncoder | None = None,
    device: str = "cpu",
) -> BTTrainResult:
    """Train on ``train`` (motion (T, 133) [rad], text) pairs, select by val corpus BLEU-4.

    The motion tokenizer is frozen; its codes and the chunk statistics are computed once.
    With ``out_dir``, ``best/`` and ``last/`` checkpoints are written after every epoch;
    ``provenance`` (e.g. ``{"data_fingerprint": ...}``) is stored in their ``extra``.
    ``sentence_encoder`` defaults to all-MiniLM-L6-v2 when the semantic loss is on.
    """
    cfg = config or BackTranslatorConfig()
    tc = train_config or BTTrainConfig()
    if tc.epochs < 1:
        raise InvalidInputError(f"epochs must be >= 1, got {tc.epochs}")
    if len(train) == 0 or len(val) == 0:
        raise InvalidInputError(f"need train and val pairs, got {len(train)} and {len(val)}")
    torch.manual_seed(tc.seed)
    rng = random.Random(tc.seed)
    tokenizer = tokenizer.to(device).eval().requires_grad_(False)
    train_texts = [t for _, t in train]
    cfg.vocab_sizes = dict(tokenizer.vocab_sizes)
    cfg.content_vocab = content_vocabulary(train_texts)
    text_tok = load_text_tokenizer(
        cfg.text_tokenizer if not cfg.pretrained else cfg.pretrained, train_texts
    )
    model = HybridFSQT5(
        cfg, text_vocab=len(text_tok), pad_id=text_tok.pad_token_id, eos_id=text_tok.eos_token_id
    ).to(device)
    bt = BackTranslator(model, tokenizer, text_tok)

    train_feats = extract_features(tokenizer, [m for m, _ in train])
    val_items = list(val)[: tc.val_max] if tc.val_max else list(val)
    val_feats = extract_features(tokenizer, [m for m, _ in val_items])
    val_refs = [t for _, t in val_items]
    word_id = {w: i + 1 for i, w in enumerate(cfg.content_vocab)}
    ctc = [[word_id[w] for w in content_words(t) if w in word_id] for t in train_texts]
    sem = None
    if cfg.w_sem > 0:
        enc = sentence_encoder or SentenceEncoder(device=device)
        sem = torch.from_numpy(enc.encode(train_texts))

    opt = torch.optim.AdamW(model.parameters(), lr=tc.lr, weight_decay=tc.weight_decay)
    steps_per_epoch = math.ceil(len(train) / tc.batch_size)
    total = steps_per_epoch * tc.epochs
    curves = CurveLog(None if out_dir is None else Path(out_dir) / "log.jsonl")
    update = 0
    gen = torch.Generator(device=device).manual_seed(tc.seed)
    history: list[dict] = []
    best, best_epoch, stale = -1.0, -1, 0
    order = list(range(len(train)))
    resume_path = None if out_dir is None else Path(out_dir) / "resume.pt"
    state = load_state(resume_path) if resume_path is not None and tc.resume else None
    start = 0
    if state is not None:  # an interrupted run: continue after its last finished epoch
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        start, update, order = int(state["epoch"]) + 1, int(state["update"]), list(state["order"])
        history, best_state = list(state["history"]), state["best_state"]
        best, best_epoch, stale = (
            float(state["best"]),
            int(state["best_epoch"]),
            int(state["stale"]),
        )
        rng.setstate(state["rng"])
        gen.set_state(state["gen"])
        torch.set_rng_state(state["torch_rng"])
        for row in history:  # the curve as of the saved epoch (a torn tail is dropped)
            curves.write(row)
        if stale >= tc.patience:
            start = tc.epochs  # it had already stopped early
    for epoch in range(start, tc.epochs):
        model.train()
        rng.shuffle(order)
        sums: dict[str, float] = {}
        bar = progress(steps_per_epoch, f"bt epoch {epoch}", enabled=tc.progress)
        for s in range(steps_per_epoch):
            idx = order[s * tc.batch_size : (s + 1) * tc.batch_size]
            codes, stats, mask = collate_features([train_feats[i] for i in idx], device)
            labels = _encode_texts(text_tok, [train_texts[i] for i in idx]).to(device)
            tl = torch.tensor([len(ctc[i]) for i in idx], dtype=torch.long)
            tg = torch.zeros(len(idx), max(1, int(tl.max())), dtype=torch.long)
            for b, i in enumerate(idx):
                tg[b, : len(ctc[i])] = torch.tensor(ctc[i], dtype=torch.long)
            losses = model(
                codes, stats, mask, labels,
                ctc_targets=tg.to(device), ctc_lengths=tl.to(device),
                sentence_embedding=None if sem is None else sem[idx].to(device),
                generator=gen,
            )  # fmt: skip
            opt.zero_grad(set_to_none=True)
            losses["loss"].backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), tc.grad_clip)
            # the shared schedule: linear warm-up, then cosine decay to 0 at the last update
            apply_lr(opt, lr_factor(update, total=total, warmup=tc.warmup_updates, min_ratio=0.0))
            opt.step()
            update += 1
            bar.update(1)
            for k, v in losses.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
            bar.set_postfix(loss=f"{float(losses['loss'].detach()):.3f}")
        hyps = bt.translate_features(val_feats)
        bleu = corpus_bleu(hyps, val_refs)
        row = {"epoch": epoch, **{k: v / steps_per_epoch for k, v in sums.items()}, **bleu}
        bar.close()
        history.append(row)
        curves.write(row)
        if tc.progress:
            tqdm.write(
                json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()})
            )
        improved = bleu["bleu4"] > best
        if improved:
            best, best_epoch, stale = bleu["bleu4"], epoch, 0
            best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
        else:
            stale += 1
        if out_dir is not None:
            extra = {"history": history, "best_epoch": best_epoch, "best_val_bleu4": best}
            extra |= dict(provenance or {})
            bt.save(Path(out_dir) / "last", extra=extra)
            if improved:
                bt.save(Path(out_dir) / "best", extra=extra)
            save_state(resume_path, {
                "model": model.state_dict(), "optimizer": opt.state_dict(), "epoch": epoch,
                "update": update, "order": order, "history": history, "best_state": best_state,
                "best": best, "best_epoch": best_epoch, "stale": stale, "rng": rng.getstate(),
                "gen": gen.get_state(), "torch_rng": torch.get_rng_state(),
            })  # fmt: skip
        if stale >= tc.patience:
            break
    model.load_state_dict(best_state)
    model.eval().requires_grad_(False)
    return BTTrainResult(bt, best_bleu4=best, best_epoch=best_epoch, history=history)


def _load_pairs(args: argparse.Namespace, split: str) -> list[tuple[np.ndarray, str]]:
    if args.how2sign:
        from robostar_data import how2sign

        motions = how2sign.load_split(args.how2sign, split, on_error="skip")
    else:
        from robostar_data.synth import SynthSign

        motions = SynthSign.cached(args.synth_cache, args.data_seed).split(split)
    return [(m.data, m.text) for m in motions]


def main(argv: list[str] | None = None) -> None:
    """CLI: train a back-translator and write ``--out``/best and ``--out``/last."""
    ap = argparse.ArgumentParser(description="Train the Hybrid FSQ-T5 back-translator.")
    ap.add_argument("--tokenizer", required=True, help="frozen MotionTokenizer checkpoint (.pt)")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--synth", action="store_true", help="train on SynthSign")
    src.add_argument("--how2sign", metavar="ROOT", help="How2Sign SMPL-X root (SOKE layout)")
    ap.add_argument("--data-seed", type=int, default=0, help="SynthSign seed")
    ap.add_argument("--synth-cache", default="outputs/cache/synthsign", help="SynthSign npz cache")
    ap.add_argument("--threads", type=int, help="torch CPU threads")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--pretrained", help="local T5-family checkpoint dir (e.g. Flan-T5-base)")
    ap.add_argument("--text-tokenizer", default="words", help="words | bytes | a local dir")
    ap.add_argument("--d-model", type=int, default=256)
    ap.add_argument("--heads", type=int, default=8)
    ap.add_argument("--layers", type=int, default=3)
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--lr", type=float, default=5e-4)
    ap.add_argument("--max-train", type=int, help="use only the first N training pairs")
    ap.add_argument("--val-max", "--max-val", dest="val_max", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = ap.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)

    train = _load_pairs(args, "train")[: args.max_train]
    val = _load_pairs(args, "val")
    cfg = BackTranslatorConfig(
        pretrained=args.pretrained, text_tokenizer=args.text_tokenizer,
        d_model=args.d_model, d_ff=2 * args.d_model, num_layers=args.layers,
        num_heads=args.heads, d_kv=args.d_model // args.heads,
    )  # fmt: skip
    tc = BTTrainConfig(
        epochs=args.epochs, batch_size=args.batch_size, lr=args.lr, val_max=args.val_max,
        seed=args.seed,
    )  # fmt: skip
    tok = MotionTokenizer.load(args.tokenizer, device=args.device)
    from robostar_data.datasets import DataSpec, data_fingerprint

    spec = (
        DataSpec("synthsign", seed=args.data_seed)
        if args.synth
        else DataSpec("how2sign", root=Path(args.how2sign))
    )
    from robostar_training.provenance import run_record

    provenance = {"data_fingerprint": data_fingerprint(spec)} | run_record()
    res = train_backtranslator(
        train, val, tokenizer=tok, config=cfg, train_config=tc, out_dir=args.out,
        device=args.device, provenance=provenance,
    )  # fmt: skip
    summary = provenance | {
        "best_val_bleu4": res.best_bleu4,
        "best_epoch": res.best_epoch,
        "n_train": len(train),
    }
    print(json.dumps(summary | {"history": res.history}, indent=2))
    Path(args.out, "train_summary.json").write_text(json.dumps(asdict(tc) | summary, indent=2))


if __name__ == "__main__":
    main()
