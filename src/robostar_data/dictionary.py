"""Isolated-sign dictionary: word -> one or more clips (used for retrieval prototypes).

On disk a dictionary is a folder with one sub-folder per word and one ``.npz`` per clip::

    {root}/{word}/{clip}.npz      keys: data (T, 133) float32, fps (scalar) [frames/s]

Words are the folder names (as given; the paper upper-cases words for matching, which
:func:`robostar_core.text.normalize_word` does). Bad clips raise a named error naming the
file, or are skipped and reported with ``on_error="skip"``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Literal

import numpy as np

from robostar_core.motion import Motion, MotionError
from robostar_data.errors import CorruptFileError, DataError, MissingFileError

_WORD_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_'\-]*$")


def write_dictionary(root: str | Path, entries: Mapping[str, Sequence[Motion]]) -> Path:
    """Write ``word -> clips`` under ``root`` (clip files ``{k:03d}.npz``); returns ``root``."""
    root = Path(root)
    for word, clips in entries.items():
        if not _WORD_RE.match(word):
            raise DataError(f"word {word!r} cannot be a dictionary folder name")
        folder = root / word
        folder.mkdir(parents=True, exist_ok=True)
        for k, m in enumerate(clips):
            np.savez(folder / f"{k:03d}.npz", data=m.data, fps=np.float64(m.fps))
    return root


def load_dictionary(
    root: str | Path,
    *,
    on_error: Literal["raise", "skip"] = "raise",
    skipped: list[tuple[str, str]] | None = None,
) -> dict[str, list[Motion]]:
    """Read a dictionary folder -> ``{word: [Motion, ...]}`` (words and clips sorted).

    ``Motion.text`` is the word, ``Motion.name`` ``{word}/{clip stem}``. With
    ``on_error="skip"`` bad clips are left out and ``(path, reason)`` appended to ``skipped``.

    Raises:
        MissingFileError: ``root`` is not a folder.
        CorruptFileError: a clip cannot be read or is not valid (T, 133) motion.
    """
    root = Path(root)
    if not root.is_dir():
        raise MissingFileError(f"dictionary folder not found: {root}")
    if on_error not in ("raise", "skip"):
        raise DataError(f"on_error must be 'raise' or 'skip', got {on_error!r}")
    out: dict[str, list[Motion]] = {}
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        clips = []
        for f in sorted(folder.glob("*.npz")):
            try:
                clips.append(_load_clip(f, word=folder.name))
            except CorruptFileError as err:
                if on_error == "raise":
                    raise
                if skipped is not None:
                    skipped.append((str(f), str(err)))
        if clips:
            out[folder.name] = clips
    return out


def _load_clip(path: Path, *, word: str) -> Motion:
    try:
        with np.load(path) as z:
            data, fps = z["data"], float(z["fps"])
        return Motion(data, fps=fps, text=word, name=f"{word}/{path.stem}")
    except (OSError, KeyError, ValueError, MotionError) as exc:
        raise CorruptFileError(f"bad dictionary clip {path}: {exc}") from None
