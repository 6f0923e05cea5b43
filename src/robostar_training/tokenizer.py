"""Training loop of the part-wise tokenizers (paper appendix A.3).

AdamW (lr 2e-4), gradient clipping at 1.0 (per part tokenizer: they are separate models that
share a loop), bfloat16 autocast on CUDA, masked variable-length batches, loss = per part masked
Smooth-L1 on normalised features + 0.02 x commitment. Optional DDP: launched by ``torchrun``
every rank trains on its shard of each epoch's permutation (every rank runs the same number of
steps), gradients are averaged by DistributedDataParallel, rank 0 alone logs and writes.

Checkpoints (``out_dir/last.pt``, ``best.pt``) are :class:`MotionTokenizer` checkpoints (config
and normalisation statistics embedded, loadable with ``MotionTokenizer.load``) whose ``extra``
also holds the optimizer state and the loop position, so a run resumes where it stopped.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from torch.nn.parallel import DistributedDataParallel

from robostar_core.motion import layout
from robostar_core.motion.normalize import Normalizer
from robostar_generator.tokenizer.config import TokenizerConfig
from robostar_generator.tokenizer.exceptions import EmptyBatchError, ShapeError
from robostar_generator.tokenizer.metrics import evaluate_reconstruction
from robostar_generator.tokenizer.model import (
    MotionTokenizer,
    fit_normalizer,
    read_checkpoint,
    sha256_file,
)
from robostar_generator.tokenizer.objective import TokenizerObjective
from robostar_generator.tokenizer.vq import EMAVectorQuantizer
from robostar_training import distributed as dist_utils
from robostar_training.log import CurveLog, progress
from robostar_training.schedule import apply_lr, lr_factor

__all__ = [
    "TokenizerTrainConfig",
    "TrainResult",
    "batches_for_epoch",
    "collate",
    "freeze_encoders",
    "train_tokenizer",
    "warm_start",
]


@dataclass
class TokenizerTrainConfig:
    """Optimisation settings (paper: AdamW 2e-4, clip 1.0, bf16, up to 500 epochs)."""

    epochs: int = 20
    max_updates: int | None = None  # stop after this many optimizer steps (all epochs together)
    batch_size: int = 32  # per process
    lr: float = 2e-4
    weight_decay: float = 0.0
    grad_clip: float = 1.0  # max grad norm per part tokenizer
    crop_frames: int | None = 64  # random training window [frames]; None = whole sequences
    seed: int = 0
    amp: bool = True  # bf16 autocast on CUDA (ignored on CPU)
    eval_every_epochs: int = 1  # epochs between validations (0 = never)
    ckpt_every: int = 200  # steps between `last.pt` checkpoints (also at every epoch end)
    lr_schedule: str = "constant"  # "constant" or "cosine" (decay to min_lr_ratio at the end)
    warmup_updates: int = 0  # linear learning-rate warm-up [optimizer steps]
    min_lr_ratio: float = 0.1  # final lr / lr of the cosine schedule
    progress: bool = True  # tqdm bar on rank 0
    # warm start from this MotionTokenizer checkpoint: its architecture, weights and
    # normalisation statistics; the loss settings and ``extra`` of ``model_config`` apply
    init_from: str | None = None
    # train the decoders (and output projections) only: the encoders, input projections and
    # FSQ grids stay as they are, so every clip keeps exactly its tokens and a generator
    # trained on them stays valid (FSQ only: a VQ codebook moves with its EMA updates)
    decoder_only: bool = False


@dataclass
class TrainResult:
    """What :func:`train_tokenizer` returns (on every rank)."""

    tokenizer: MotionTokenizer
    history: list[dict[str, float]] = field(default_factory=list)  # one entry per log point
    last_checkpoint: Path | None = None
    best_checkpoint: Path | None = None
    sha256: str | None = None  # of best.pt (rank 0)


def collate(
    motions: Sequence[np.ndarray],
    *,
    crop_frames: int | None = None,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Pad (T_i, 133) arrays to (B, T_max, 133) with zeros; optionally random-crop to a window.

    Returns ``(data, lengths)``. Raises :class:`EmptyBatchError` for an empty list or an empty
    motion.
    """
    if not motions:
        raise EmptyBatchError("cannot collate an empty list of motions")
    clips = []
    for i, m in enumerate(motions):
        m = np.asarray(m, dtype=np.float32)
        if m.ndim != 2 or m.shape[1] != layout.DIM or m.shape[0] == 0:
            raise ShapeError(f"motion {i} must have shape (T >= 1, 133), got {m.shape}")
        if crop_frames is not None and m.shape[0] > crop_frames:
            s = int((rng or np.random.default_rng()).integers(0, m.shape[0] - crop_frames + 1))
            m = m[s : s + crop_frames]
        clips.append(m)
    T = max(c.shape[0] for c in clips)
    data = np.zeros((len(clips), T, layout.DIM), dtype=np.float32)
    for i, c in enumerate(clips):
        data[i, : c.shape[0]] = c
    return data, np.array([c.shape[0] for c in clips], dtype=np.int64)


def batches_for_epoch(
    n: int, batch_size: int, epoch: int, *, seed: int, rank: int = 0, world: int = 1
) -> list[np.ndarray]:
    """This rank's index batches for one epoch.

    One permutation per (seed, epoch), shared by all ranks, padded by wrapping so it splits
    evenly; rank r takes every world-th index. Every rank gets the same number of batches.
    """
    if n < 1:
        raise EmptyBatchError("training set is empty")
    perm = np.random.default_rng([seed, epoch]).permutation(n)
    per_rank = math.ceil(n / world)
    perm = np.resize(perm, per_rank * world)  # wrap around to an even split
    mine = perm[rank::world]
    return [mine[i : i + batch_size] for i in range(0, len(mine), batch_size)]


def _param_groups_by_part(model: MotionTokenizer) -> dict[str, list[torch.nn.Parameter]]:
    return {p: [q for q in m.parameters() if q.requires_grad] for p, m in model.parts.items()}


def warm_start(
    checkpoint: str | Path,
    model_config: TokenizerConfig,
    objective: TokenizerObjective | None = None,
) -> MotionTokenizer:
    """The tokenizer at ``checkpoint``, to be trained with ``objective`` (default: the
    paper's loss weights), with the ``extra`` of ``model_config``.

    Architecture, weights and normalisation statistics are the checkpoint's (a different
    architecture in ``model_config`` is ignored), except that ``model_config.hold_gate`` adds
    the hold gate (:mod:`.hold_gate`, new weights, starting nearly open) to a checkpoint without
    one; ``extra`` records the start point.
    """
    payload = read_checkpoint(checkpoint)
    model = MotionTokenizer.from_payload(payload)
    if model_config.hold_gate and not model.config.hold_gate:
        gated = MotionTokenizer(replace(model.config, hold_gate=True), model.normalizer)
        missing, unexpected = gated.load_state_dict(payload["state_dict"], strict=False)
        if unexpected or any(".gate_out." not in k for k in missing):
            raise ShapeError(f"cannot add a hold gate to {checkpoint}: {missing} {unexpected}")
        model = gated
    extra = dict(model_config.extra) | {
        "init_from": {"path": str(checkpoint), "sha256": sha256_file(checkpoint)},
        "init_extra": dict(model.config.extra),
    }
    model.config = replace(model.config, extra=extra)
    model.objective = objective or TokenizerObjective()
    return model


def freeze_encoders(model: MotionTokenizer) -> None:
    """Stop gradients into every part's encoder and input projection (see ``decoder_only``);
    a VQ codebook is frozen too (no EMA steps, no dead-code restarts), so every clip keeps
    its tokens with either quantizer."""
    for part in model.parts.values():
        for module in (part.encoder, part.proj_in):
            module.requires_grad_(False)
        if isinstance(part.quantizer, EMAVectorQuantizer):
            part.quantizer.frozen = True


def train_tokenizer(
    train: Sequence[np.ndarray],
    val: Sequence[np.ndarray] | None,
    *,
    model_config: TokenizerConfig,
    train_config: TokenizerTrainConfig,
    objective: TokenizerObjective | None = None,
    out_dir: str | Path,
    resume: bool = True,
    device: str | torch.device | None = None,
    normalizer: Normalizer | None = None,
    on_log: Callable[[dict[str, float]], None] | None = None,
) -> TrainResult:
    """Train a :class:`MotionTokenizer` on raw (T_i, 133) motions.

    Args:
        train, val: raw motions at ``model_config.fps``; ``val`` may be None.
        model_config, train_config: architecture and optimisation.
        objective: the loss weights (default: the paper's; a resumed run keeps its own).
        out_dir: where ``last.pt`` / ``best.pt`` go (rank 0 writes).
        resume: continue from ``out_dir/last.pt`` if it exists.
        device: default: this rank's CUDA device if available, else CPU.
        normalizer: statistics to use; default fitted on ``train`` (std floored, see
            :func:`fit_normalizer`).
        on_log: called on rank 0 with each log entry.

    Returns:
        A :class:`TrainResult`; ``tokenizer`` is the final (unwrapped) model.
    """
    tc = train_config
    info = dist_utils.setup_distributed(device=None if device is None else str(device))
    dev = info.device
    if device is not None and torch.device(device).type != dev.type:
        dev = torch.device(device)  # e.g. force CPU on a CUDA machine
    out_dir = Path(out_dir)
    last_path, best_path = out_dir / "last.pt", out_dir / "best.pt"
    if info.is_main:
        out_dir.mkdir(parents=True, exist_ok=True)

    torch.manual_seed(tc.seed)
    state = read_checkpoint(last_path) if resume and last_path.is_file() else None
    if state is not None:
        model = MotionTokenizer.from_payload(state)
        model_config = model.config
    elif tc.init_from is not None:
        model = warm_start(tc.init_from, model_config, objective)
    else:
        model = MotionTokenizer(model_config, normalizer or fit_normalizer(train), objective)
    if tc.decoder_only:
        freeze_encoders(model)
    model.to(dev).train()
    trainable = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(trainable, lr=tc.lr, weight_decay=tc.weight_decay)
    extra = dict(state.get("extra", {})) if state is not None else {}
    if state is not None and "optimizer" in extra:
        optimizer.load_state_dict(extra["optimizer"])
    step = int(extra.get("step", 0))
    epoch = int(extra.get("epoch", 0))
    batch_in_epoch = int(extra.get("batch_in_epoch", 0))
    best = float(extra.get("best_val", math.inf))
    history: list[dict[str, float]] = list(extra.get("history", []))

    wrapped: torch.nn.Module = model
    if info.world_size > 1:
        wrapped = DistributedDataParallel(
            model, device_ids=[dev.index] if dev.type == "cuda" else None
        )
    parts_params = _param_groups_by_part(model)

    def save(path: Path) -> str | None:
        if not info.is_main:
            return None
        payload_extra = {
            "optimizer": optimizer.state_dict(),
            "step": step,
            "epoch": epoch,
            "batch_in_epoch": batch_in_epoch,
            "best_val": best,
            "history": history,
            "train_config": asdict(tc),
        }
        return model.save(path, extra=payload_extra)

    def done() -> bool:
        return tc.max_updates is not None and step >= tc.max_updates

    sha = None
    total = tc.max_updates if tc.max_updates is not None else None
    bar = progress(total, "tokenizer", enabled=tc.progress and info.is_main, initial=step)
    curves = CurveLog(out_dir / "log.jsonl" if info.is_main else None, resume=state is not None)
    rng = np.random.default_rng([tc.seed, info.rank, step])
    t0 = time.time()
    while epoch < tc.epochs and not done():
        batches = batches_for_epoch(
            len(train), tc.batch_size, epoch, seed=tc.seed, rank=info.rank, world=info.world_size
        )
        if bar.total is None:
            bar.total = len(batches) * tc.epochs
        running: dict[str, float] = {}
        for bi in range(batch_in_epoch, len(batches)):
            data, lengths = collate(
                [train[i] for i in batches[bi]], crop_frames=tc.crop_frames, rng=rng
            )
            with dist_utils.autocast_context(dev, enabled=tc.amp):
                out = wrapped(torch.from_numpy(data).to(dev), torch.from_numpy(lengths).to(dev))
                loss, logs = model.loss(out)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            apply_lr(
                optimizer,
                lr_factor(
                    step,
                    total=bar.total or 1,
                    warmup=tc.warmup_updates,
                    kind=tc.lr_schedule,
                    min_ratio=tc.min_lr_ratio,
                ),
            )
            for params in parts_params.values():
                torch.nn.utils.clip_grad_norm_(params, tc.grad_clip)
            optimizer.step()
            step += 1
            batch_in_epoch = bi + 1
            for k, v in logs.items():
                running[k] = running.get(k, 0.0) + v
            bar.update(1)
            bar.set_postfix(epoch=epoch, loss=f"{logs['loss']:.4f}")
            if tc.ckpt_every and step % tc.ckpt_every == 0:
                save(last_path)
            if done():
                break
        n_batches = max(1, batch_in_epoch)
        entry = {k: v / n_batches for k, v in running.items()}
        entry.update(epoch=float(epoch), step=float(step), seconds=time.time() - t0)
        if batch_in_epoch >= len(batches):
            epoch += 1
            batch_in_epoch = 0
        validate = val is not None and len(val) > 0 and tc.eval_every_epochs > 0
        if validate and (epoch % tc.eval_every_epochs == 0 or done() or epoch >= tc.epochs):
            metrics = evaluate_reconstruction(model, val, batch_size=tc.batch_size)
            model.train()
            entry.update({f"val_{k}": v for k, v in metrics.items()})
            if metrics["norm_mae"] < best:
                best = metrics["norm_mae"]
                if info.is_main:
                    sha = save(best_path)
        history.append(entry)
        curves.write(entry)
        if info.is_main and on_log is not None:
            on_log(entry)
        save(last_path)
        dist_utils.barrier()
    bar.close()
    if info.is_main:
        sha = save(best_path) if not best_path.is_file() else sha256_file(best_path)
    dist_utils.barrier()
    return TrainResult(
        tokenizer=model.eval(),
        history=history,
        last_checkpoint=last_path,
        best_checkpoint=best_path,
        sha256=sha,
    )
