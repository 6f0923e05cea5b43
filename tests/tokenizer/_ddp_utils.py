"""Helpers to run a function in N CPU processes with gloo, as torchrun would set them up."""

from __future__ import annotations

import os
import socket
from collections.abc import Callable

import torch.multiprocessing as mp


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _entry(rank: int, world: int, port: int, fn: Callable, args: tuple) -> None:
    os.environ.update(
        {
            "MASTER_ADDR": "127.0.0.1",
            "MASTER_PORT": str(port),
            "RANK": str(rank),
            "LOCAL_RANK": str(rank),
            "WORLD_SIZE": str(world),
            "OMP_NUM_THREADS": "1",
        }
    )
    import torch

    torch.set_num_threads(1)
    fn(rank, *args)


def run_processes(fn: Callable, world: int, *args: object) -> None:
    """Run ``fn(rank, *args)`` in ``world`` spawned processes; raises if any fails."""
    mp.spawn(_entry, args=(world, free_port(), fn, args), nprocs=world, join=True)
