"""A fast single-file cache of many motions: one ``.npz`` (frames concatenated + offsets)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robostar_core.motion import Motion, MotionError
from robostar_data.errors import CorruptFileError, MissingFileError


def write_motion_file(path: str | Path, motions: Sequence[Motion]) -> Path:
    """Write motions (data, fps, text, name) to one uncompressed ``.npz``; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.concatenate([m.data for m in motions]) if motions else np.zeros((0, 133), np.float32)
    np.savez(
        path,
        data=data,
        lengths=np.array([m.n_frames for m in motions], dtype=np.int64),
        fps=np.array([m.fps for m in motions], dtype=np.float64),
        text=np.array([m.text for m in motions], dtype=str),
        name=np.array([m.name for m in motions], dtype=str),
    )
    return path


def read_motion_file(path: str | Path) -> list[Motion]:
    """Read a file written by :func:`write_motion_file`.

    Raises:
        MissingFileError: no such file.
        CorruptFileError: unreadable or inconsistent content (the message names the file).
    """
    path = Path(path)
    if not path.is_file():
        raise MissingFileError(f"motion cache not found: {path}")
    try:
        with np.load(path) as f:
            data, lengths = f["data"], f["lengths"]
            fps, text, name = f["fps"], f["text"], f["name"]
            if lengths.sum() != data.shape[0] or not (
                len(lengths) == len(fps) == len(text) == len(name)
            ):
                raise ValueError("lengths do not match the stored frames")
            chunks = np.split(data, np.cumsum(lengths)[:-1]) if len(lengths) else []
            return [
                Motion(c, fps=float(r), text=str(t), name=str(n))
                for c, r, t, n in zip(chunks, fps, text, name, strict=True)
            ]
    except (OSError, KeyError, ValueError, MotionError) as exc:
        raise CorruptFileError(f"cannot read motion cache {path}: {exc}") from None
