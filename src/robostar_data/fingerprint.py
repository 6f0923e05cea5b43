"""Corpus fingerprints: which data a trained artefact was made from.

A trained model is only meaningful against the corpus it was trained on. Every trained
artefact (tokenizer, generator, back-translator, ASR domain LM) records the fingerprint of
its training data; a test compares the embedded default's with today's corpus, so a change
to the corpus code can never again silently invalidate the shipped model.

A fingerprint is ``"<kind>-<16 hex digits>"``, the head of a sha256 over:

* :func:`motions_fingerprint` (any loaded corpus, e.g. How2Sign): every clip's name, text
  and frame count, and a sample of its frames (every 16th frame, rounded to 1e-3 rad, so
  that last-bit differences between machines do not change it);
* :func:`how2sign_fingerprint`: a How2Sign-layout folder's annotation CSVs and the names and
  sizes of its frame files (without loading them);
* :func:`synthsign_fingerprint`: the generation parameters (corpus cache version, sign
  inventory hash, seed, fps), every split's sentences, glosses and non-manual markers, and
  the rendered motion of the first two sentences of each split (renderer changes that keep
  the sentences show up there).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "frames_digest",
    "how2sign_fingerprint",
    "motions_fingerprint",
    "synthsign_fingerprint",
]

FRAME_STRIDE = 16
ROUND = 1e-3  # [rad] frames are hashed after rounding to this step


def frames_digest(h: Any, data: np.ndarray, *, stride: int = FRAME_STRIDE) -> None:
    """Feed every ``stride``-th frame of a (T, D) array, rounded to ``ROUND``, into ``h``."""
    x = np.asarray(data, dtype=np.float64)[::stride]
    h.update(np.round(x / ROUND).astype(np.int64).tobytes())


def _finish(kind: str, h: Any) -> str:
    return f"{kind}-{h.hexdigest()[:16]}"


def motions_fingerprint(splits: dict[str, Sequence[Any]], *, kind: str = "motions") -> str:
    """Fingerprint of loaded splits ``{split: [Motion, ...]}`` (see the module docstring)."""
    h = hashlib.sha256()
    for split in sorted(splits):
        h.update(f"[{split}]".encode())
        for m in splits[split]:
            h.update(json.dumps([m.name, m.text, int(m.n_frames), float(m.fps)]).encode())
            frames_digest(h, m.data)
    return _finish(kind, h)


def synthsign_fingerprint(corpus: Any, *, render_per_split: int = 2) -> str:
    """Fingerprint of a :class:`~robostar_data.synth.SynthSign` corpus.

    Cheap: renders ``render_per_split`` sentences per split (about 0.1 s), not the corpus.
    """
    h = hashlib.sha256()
    h.update(json.dumps(corpus._config(), sort_keys=True).encode())
    splits: Iterable[str] = corpus._sentences
    for split in splits:
        for s in corpus.sentence_objects(split):
            h.update(json.dumps([s.gloss, s.marker, s.neg_index]).encode())
    from robostar_data.synth.render import solve_batched

    segments = [
        corpus._item_timeline(split, i)
        for split in corpus._sentences
        for i in range(min(render_per_split, len(corpus._sentences[split])))
    ]
    for data in solve_batched(segments):  # the corpus' own rendering path
        frames_digest(h, data, stride=1)
    return _finish(f"synthsign{corpus.seed}", h)


def how2sign_fingerprint(root: str | Path, splits: Sequence[str] = ("train", "val", "test")) -> str:
    """Fingerprint of a How2Sign-layout folder without loading it: each split's annotation
    CSV bytes and the sorted (path, size) list of its frame pickles."""
    from robostar_data.how2sign import default_csv_path

    root = Path(root)
    h = hashlib.sha256()
    for split in splits:
        csv = default_csv_path(root, split)
        h.update(f"[{split}]".encode())
        if csv.is_file():
            h.update(csv.read_bytes())
        poses = root / split / "poses"
        if poses.is_dir():
            for f in sorted(poses.rglob("*.pkl")):
                h.update(f"{f.relative_to(poses)}:{f.stat().st_size}".encode())
    return _finish("how2sign", h)
