from __future__ import annotations

from pathlib import Path

import pytest
import torch

from robostar_training import distributed as D

from ._ddp_utils import run_processes

TORCHRUN_VARS = ("RANK", "LOCAL_RANK", "WORLD_SIZE")


@pytest.fixture
def no_torchrun_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in TORCHRUN_VARS:
        monkeypatch.delenv(name, raising=False)


def test_single_process_defaults(no_torchrun_env: None) -> None:
    info = D.setup_distributed(device="cpu")
    assert info.world_size == 1 and info.rank == 0 and info.backend is None and info.is_main
    assert D.is_main() and D.world_size() == 1 and not D.is_distributed()
    D.barrier()  # no-op without a group
    D.cleanup()  # no-op without a group


def test_rank_without_world_size_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RANK", "0")
    monkeypatch.delenv("WORLD_SIZE", raising=False)
    with pytest.raises(D.DistributedError, match="WORLD_SIZE"):
        D.setup_distributed(device="cpu")


def test_bad_rank_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RANK", "3")
    monkeypatch.setenv("WORLD_SIZE", "2")
    with pytest.raises(D.DistributedError, match="RANK=3"):
        D.setup_distributed(device="cpu")


def test_non_integer_env_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RANK", "zero")
    monkeypatch.setenv("WORLD_SIZE", "2")
    with pytest.raises(D.DistributedError, match="'zero'"):
        D.setup_distributed(device="cpu")


def test_unwrap_and_autocast() -> None:
    lin = torch.nn.Linear(2, 2)
    assert D.unwrap(torch.nn.DataParallel(lin)) is lin
    assert D.unwrap(lin) is lin
    with D.autocast_context("cpu"):
        y = lin(torch.ones(1, 2))
    assert y.dtype == torch.float32


def _worker_allreduce(rank: int, out_dir: str) -> None:
    info = D.setup_distributed(device="cpu")
    assert info.backend == "gloo" and info.world_size == 2 and info.rank == rank
    assert D.is_main() == (rank == 0)
    t = torch.tensor([float(rank + 1)])
    torch.distributed.all_reduce(t)
    D.barrier()
    Path(out_dir, f"rank{rank}.txt").write_text(f"{t.item()} {D.world_size()}")
    D.cleanup()
    assert not torch.distributed.is_initialized()


def test_two_process_gloo(tmp_path: Path) -> None:
    run_processes(_worker_allreduce, 2, str(tmp_path))
    for r in range(2):
        assert (tmp_path / f"rank{r}.txt").read_text() == "3.0 2"
