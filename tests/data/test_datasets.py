from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robostar_data.datasets import DataSpec, UnknownSourceError, load_motions


def _snapshot(path: Path) -> None:
    rng = np.random.default_rng(0)
    lengths = np.array([5, 9, 3])
    np.savez(
        path,
        config=np.array(json.dumps({"fps": 30.0, "sentences": {"val": ["a", "b", "c"]}})),
        val_data=rng.normal(0, 0.1, (lengths.sum(), 133)).astype(np.float32),
        val_lengths=lengths,
    )


def test_npz_snapshot_source_and_resampling(tmp_path: Path) -> None:
    path = tmp_path / "snap.npz"
    _snapshot(path)
    spec = DataSpec("npz", root=path)
    same = load_motions(spec, "val", fps=30.0)
    assert [m.data.shape[0] for m in same] == [5, 9, 3] and [m.text for m in same] == [
        "a",
        "b",
        "c",
    ]
    resampled = load_motions(spec, "val", fps=15.0)
    assert all(m.fps == 15.0 for m in resampled)
    assert [m.data.shape[0] for m in resampled] == [max(1, round(n / 2)) for n in (5, 9, 3)]


def test_bad_sources(tmp_path: Path) -> None:
    with pytest.raises(UnknownSourceError, match="'mocap'"):
        load_motions(DataSpec("mocap"), "train")
    with pytest.raises(UnknownSourceError, match="--root"):
        load_motions(DataSpec("npz"), "train")
    path = tmp_path / "snap.npz"
    _snapshot(path)
    with pytest.raises(UnknownSourceError, match="'train'"):
        load_motions(DataSpec("npz", root=path), "train")
