"""Resumable training state, shared by the training loops (generator, baselines,
back-translator; the tokenizer's ``last.pt`` is its model payload with the same fields).

:func:`save_state` writes atomically (a temporary file, then a rename), so a run killed while
saving keeps its previous state; :func:`load_state` returns ``None`` when there is none and
raises :class:`ResumeError` naming the file when it cannot be read.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from robostar_training.errors import ResumeError

__all__ = ["ResumeError", "load_state", "save_state"]


def save_state(path: str | Path, state: dict[str, Any]) -> Path:
    """Write ``state`` (tensors, state dicts, plain Python values) to ``path`` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(state, tmp)
    tmp.replace(path)
    return path


def load_state(path: str | Path, *, required: tuple[str, ...] = ()) -> dict[str, Any] | None:
    """The state saved at ``path``, or ``None`` if there is no file.

    Raises:
        ResumeError: unreadable file, or a key of ``required`` missing.
    """
    path = Path(path)
    if not path.is_file():
        return None
    try:
        # our own files: they hold Python RNG states and histories, not only tensors
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # torch raises assorted errors on truncated or foreign files
        raise ResumeError(f"cannot resume from {path}: {type(exc).__name__}: {exc}") from None
    missing = [k for k in required if k not in state]
    if missing:
        raise ResumeError(f"cannot resume from {path}: missing {missing}")
    return state
