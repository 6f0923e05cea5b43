"""A small training loop shared by the two baselines.

Same optimisation as the generator's :class:`~robostar_training.Trainer` where it
applies (AdamW, two learning rates: pretrained backbone vs new modules, gradient clipping at
1.0, shuffled micro-batches from a seeded ``random.Random``), with an update budget and an
optional wall-time budget. A model provides ``network``, ``loss(batch, rng) -> (loss, logs)``,
``new_parameters()`` and ``pretrained_parameters()``.
"""

from __future__ import annotations

import random
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from robostar_training.checkpoint import load_state, save_state
from robostar_training.errors import TrainingConfigError, TrainingInputError
from robostar_training.log import CurveLog, progress
from robostar_training.schedule import apply_lr, lr_factor


@dataclass
class BaselineTrainConfig:
    """Optimisation options of :func:`train_baseline`.

    Attributes:
        max_updates: optimizer updates; max_seconds: optional wall-time cap [s].
        batch_size: examples per update.
        lr_new, lr_backbone: AdamW learning rates (paper values 1e-4 / 2e-5).
        weight_decay, grad_clip: AdamW decay and max gradient norm (0 = no clipping).
        lr_schedule, warmup_updates, min_lr_ratio: the shared schedule
            (:func:`robostar_training.schedule.lr_factor`; default constant).
        log_every: updates between log rows (the first update is always logged).
        seed: data order and torch seed.
        progress: tqdm bar.
    """

    max_updates: int = 1000
    max_seconds: float | None = None
    batch_size: int = 16
    lr_new: float = 1e-4
    lr_backbone: float = 2e-5
    weight_decay: float = 0.01
    grad_clip: float = 1.0
    lr_schedule: str = "constant"
    warmup_updates: int = 0
    min_lr_ratio: float = 0.1
    log_every: int = 10
    seed: int = 0
    progress: bool = True

    def __post_init__(self) -> None:
        if self.max_updates < 1 or self.batch_size < 1 or self.log_every < 1:
            raise TrainingConfigError(
                f"max_updates={self.max_updates}, batch_size={self.batch_size}, "
                f"log_every={self.log_every} must all be >= 1"
            )


def train_baseline(
    model: Any,
    examples: Sequence[Any],
    config: BaselineTrainConfig,
    *,
    log_path: str | Path | None = None,
    resume_path: str | Path | None = None,
    ckpt_every: int = 100,
) -> list[dict[str, float]]:
    """Train ``model`` in place; returns the log rows (``step``, ``sec``, ``loss``, ...).

    ``log_path`` (optional) receives the rows as JSON lines, like the generator's log.
    ``resume_path`` (optional): the resumable state (network, optimizer, data order, RNGs) is
    saved there every ``ckpt_every`` updates and at the end, and a run that finds it
    continues from it; the result equals an uninterrupted run.
    """
    if not examples:
        raise TrainingInputError("the training split is empty")
    rng = random.Random(config.seed)
    torch.manual_seed(config.seed)
    net = model.network
    pre = model.pretrained_parameters()
    groups = [{"params": model.new_parameters(), "lr": config.lr_new}]
    if pre:
        groups.append({"params": pre, "lr": config.lr_backbone})
    opt = torch.optim.AdamW(groups, weight_decay=config.weight_decay)
    order = list(range(len(examples)))
    bs = min(config.batch_size, len(order))
    curves = CurveLog(log_path, resume=True)
    t0 = time.perf_counter()
    bar = progress(config.max_updates, f"train {model.kind}", enabled=config.progress)
    pos, first = len(order), 1
    state = load_state(resume_path) if resume_path is not None else None
    if state is not None:
        net.load_state_dict(state["network"])
        opt.load_state_dict(state["optimizer"])
        order, pos, first = list(state["order"]), int(state["pos"]), int(state["step"]) + 1
        rng.setstate(state["rng"])
        torch.set_rng_state(state["torch_rng"])
        curves = CurveLog(log_path)  # the curve as of the saved step (later rows were lost)
        for row in state["rows"]:
            curves.write(row)
        bar.update(first - 1)

    def save(step: int) -> None:
        if resume_path is not None:
            save_state(resume_path, {
                "network": net.state_dict(), "optimizer": opt.state_dict(), "order": order,
                "pos": pos, "step": step, "rng": rng.getstate(),
                "torch_rng": torch.get_rng_state(), "rows": curves.rows,
            })  # fmt: skip

    step = first - 1
    for step in range(first, config.max_updates + 1):
        if pos + bs > len(order):
            rng.shuffle(order)
            pos = 0
        batch = [examples[i] for i in order[pos : pos + bs]]
        pos += bs
        net.train()
        loss, logs = model.loss(batch, rng)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if config.grad_clip > 0:
            norm = torch.nn.utils.clip_grad_norm_(net.parameters(), config.grad_clip)
            logs["grad_norm"] = float(norm)
        apply_lr(
            opt,
            lr_factor(
                step - 1,
                total=config.max_updates,
                warmup=config.warmup_updates,
                kind=config.lr_schedule,
                min_ratio=config.min_lr_ratio,
            ),
        )
        opt.step()
        bar.update(1)
        elapsed = time.perf_counter() - t0
        out_of_time = config.max_seconds is not None and elapsed >= config.max_seconds
        if step == 1 or step % config.log_every == 0 or step == config.max_updates or out_of_time:
            curves.write({"step": step, "sec": round(elapsed, 3), **logs})
            bar.set_postfix(loss=f"{logs['loss']:.3f}")
        if step % ckpt_every == 0:
            save(step)
        if out_of_time:
            break
    save(step)
    bar.close()
    net.eval()
    return curves.rows
