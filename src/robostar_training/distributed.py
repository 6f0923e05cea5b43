"""Optional torch.distributed (DDP) helpers keyed on torchrun's environment variables.

Launched by ``torchrun --nproc_per_node=N script.py`` the variables ``RANK``, ``LOCAL_RANK`` and
``WORLD_SIZE`` are set and :func:`setup_distributed` initialises a process group; launched as a
plain ``python script.py`` they are absent and every helper degrades to its single-process
meaning (``is_main() is True``, ``world_size() == 1``, ``barrier()`` does nothing). Rank 0 alone
logs and writes checkpoints; :func:`unwrap` strips the DDP wrapper before ``state_dict()``.

Backend: ``nccl`` when CUDA is available, ``gloo`` otherwise (CPU tests use gloo).
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass

import torch
import torch.distributed as dist

from robostar_training.errors import DistributedError

__all__ = [
    "DistributedError",
    "DistributedInfo",
    "autocast_context",
    "barrier",
    "cleanup",
    "is_distributed",
    "is_main",
    "rank",
    "setup_distributed",
    "unwrap",
    "world_size",
]


@dataclass(frozen=True)
class DistributedInfo:
    """What :func:`setup_distributed` decided.

    Attributes:
        rank: global rank of this process (0 when not distributed).
        local_rank: rank on this node; selects the CUDA device.
        world_size: number of processes (1 when not distributed).
        device: the torch device this process should use.
        backend: the process-group backend, or ``None`` for a single process.
    """

    rank: int
    local_rank: int
    world_size: int
    device: torch.device
    backend: str | None

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def _env_int(name: str) -> int | None:
    value = os.environ.get(name)
    if value is None or value == "":
        return None
    try:
        return int(value)
    except ValueError:
        raise DistributedError(f"environment variable {name}={value!r} is not an integer") from None


def setup_distributed(backend: str | None = None, *, device: str | None = None) -> DistributedInfo:
    """Initialise the default process group if torchrun's variables are set.

    Args:
        backend: ``"nccl"``/``"gloo"``; default nccl on CUDA else gloo.
        device: force a device type (``"cpu"``/``"cuda"``); default CUDA when available.

    Returns:
        The :class:`DistributedInfo` for this process. Calling it again after the group is up
        returns the same information without re-initialising.
    """
    use_cuda = torch.cuda.is_available() if device is None else device.startswith("cuda")
    world = _env_int("WORLD_SIZE")
    rank_ = _env_int("RANK")
    local = _env_int("LOCAL_RANK")
    if rank_ is not None and world is None:
        raise DistributedError("RANK is set but WORLD_SIZE is not; launch with torchrun")
    if rank_ is None or world is None or world <= 1:  # plain single-process run
        dev = torch.device("cuda") if use_cuda else torch.device("cpu")
        return DistributedInfo(0, 0, 1, dev, None)
    if not 0 <= rank_ < world:
        raise DistributedError(f"RANK={rank_} outside [0, WORLD_SIZE={world})")
    local = rank_ if local is None else local
    if backend is None:
        backend = "nccl" if use_cuda else "gloo"
    if use_cuda:
        torch.cuda.set_device(local)
        dev = torch.device("cuda", local)
    else:
        dev = torch.device("cpu")
    if not dist.is_initialized():
        dist.init_process_group(backend=backend, rank=rank_, world_size=world)
    return DistributedInfo(rank_, local, world, dev, backend)


def is_distributed() -> bool:
    """True when a process group is initialised with more than one process."""
    return dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1


def rank() -> int:
    """Global rank; 0 when not distributed."""
    return dist.get_rank() if dist.is_available() and dist.is_initialized() else 0


def world_size() -> int:
    """Number of processes; 1 when not distributed."""
    return dist.get_world_size() if dist.is_available() and dist.is_initialized() else 1


def is_main() -> bool:
    """True on rank 0 (and in a single process): the process that logs and writes."""
    return rank() == 0


def barrier() -> None:
    """Synchronise all ranks; a no-op without a process group."""
    if dist.is_available() and dist.is_initialized():
        dist.barrier()


def cleanup() -> None:
    """Destroy the default process group, only if one was initialised."""
    if dist.is_available() and dist.is_initialized():
        dist.destroy_process_group()


def unwrap(model: torch.nn.Module) -> torch.nn.Module:
    """Return the bare module under DistributedDataParallel / DataParallel / torch.compile."""
    while True:
        if isinstance(model, (torch.nn.parallel.DistributedDataParallel, torch.nn.DataParallel)):
            model = model.module
        elif hasattr(model, "_orig_mod"):  # torch.compile's OptimizedModule
            model = model._orig_mod
        else:
            return model


def autocast_context(
    device: torch.device | str, *, enabled: bool = True
) -> contextlib.AbstractContextManager:
    """bfloat16 autocast on CUDA; a ``nullcontext`` on CPU (or when ``enabled`` is False)."""
    dev = torch.device(device)
    if enabled and dev.type == "cuda":
        return torch.autocast(device_type="cuda", dtype=torch.bfloat16)
    return contextlib.nullcontext()
