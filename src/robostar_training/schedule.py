"""Learning-rate schedules shared by the training loops (tokenizer, generator, back-translator).

``lr_factor`` multiplies each parameter group's base learning rate:

* ``"constant"``: 1 after a linear warm-up;
* ``"cosine"``: linear warm-up over ``warmup`` updates from ``1 / warmup`` to 1, then a cosine
  decay to ``min_ratio`` at update ``total`` (held there afterwards), as in nanoGPT.
"""

from __future__ import annotations

import math

import torch

__all__ = ["SCHEDULES", "apply_lr", "lr_factor"]

SCHEDULES = ("constant", "cosine")


def lr_factor(
    step: int, *, total: int, warmup: int = 0, kind: str = "cosine", min_ratio: float = 0.1
) -> float:
    """Multiplier of the base learning rate at optimizer update ``step`` (0-based).

    Raises:
        ValueError: an unknown ``kind`` or a ratio outside [0, 1].
    """
    if kind not in SCHEDULES:
        raise ValueError(f"unknown lr schedule {kind!r}; expected one of {SCHEDULES}")
    if not 0.0 <= min_ratio <= 1.0:
        raise ValueError(f"min_ratio must be in [0, 1], got {min_ratio}")
    if warmup > 0 and step < warmup:
        return (step + 1) / warmup
    if kind == "constant":
        return 1.0
    span = max(1, total - warmup)
    progress = min(1.0, (step - warmup) / span)
    return min_ratio + (1.0 - min_ratio) * 0.5 * (1.0 + math.cos(math.pi * progress))


def apply_lr(optimizer: torch.optim.Optimizer, factor: float) -> None:
    """Set every group's lr to its ``initial_lr`` (recorded on first call) times ``factor``."""
    for group in optimizer.param_groups:
        group.setdefault("initial_lr", group["lr"])
        group["lr"] = group["initial_lr"] * factor
