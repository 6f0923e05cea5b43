"""Where the tokenizer's training / evaluation motion comes from (scripts use this).

Sources:

- ``synthsign``: the embedded corpus (``robostar_data.synth.SynthSign``), splits
  ``train``/``val``/``test``/``oov``; rendered once and cached as npz under ``cache_dir``.
- ``how2sign``: SOKE's How2Sign SMPL-X layout at ``root`` (``robostar_data.how2sign``),
  splits ``train``/``val``/``test``.
- ``npz``: a frozen corpus snapshot at ``root``, in the format of ``SynthSign.save_cache``
  (``config`` JSON with ``fps`` and per-split ``sentences``; ``{split}_data`` (sum T, 133) and
  ``{split}_lengths``). Pins the data while the generator code evolves.

Every motion is resampled to the requested frame rate when it differs (slerp on rotations).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.motion import Motion
from robostar_core.motion.resample import resample
from robostar_data.errors import UnknownSourceError

__all__ = ["SOURCES", "DataSpec", "data_fingerprint", "load_motions"]

SOURCES = ("synthsign", "how2sign", "npz")


@dataclass(frozen=True)
class DataSpec:
    """Which motion to load.

    Attributes:
        source: ``"synthsign"`` or ``"how2sign"``.
        root: How2Sign root folder (required for how2sign).
        seed: SynthSign corpus seed.
        n_sentences: SynthSign corpus size (None = its default).
        cache_dir: SynthSign npz cache folder (None = render in memory each time).
    """

    source: str = "synthsign"
    root: Path | None = None
    seed: int = 0
    n_sentences: int | None = None
    cache_dir: Path | None = None


def load_motions(
    spec: DataSpec, split: str, *, fps: float = layout.DEFAULT_FPS, progress: bool = False
) -> list[Motion]:
    """Motions of one split at ``fps`` [frames/s]."""
    if spec.source == "synthsign":
        from robostar_data.synth import SynthSign

        kw = {} if spec.n_sentences is None else {"n_sentences": spec.n_sentences}
        if spec.cache_dir is not None:
            corpus = SynthSign.cached(spec.cache_dir, spec.seed, progress=progress, **kw)
        else:
            corpus = SynthSign(spec.seed, **kw)
        motions = corpus.split(split, progress=progress)
    elif spec.source == "how2sign":
        if spec.root is None:
            raise UnknownSourceError("source 'how2sign' needs a root folder (--root)")
        from robostar_data import how2sign

        motions = how2sign.load_split(spec.root, split, on_error="skip")
    elif spec.source == "npz":
        if spec.root is None:
            raise UnknownSourceError("source 'npz' needs the snapshot file (--root)")
        motions = _load_snapshot(Path(spec.root), split)
    else:
        raise UnknownSourceError(f"unknown data source {spec.source!r}; expected one of {SOURCES}")
    return [m if abs(m.fps - fps) < 1e-6 else resample(m, fps) for m in motions]


def data_fingerprint(spec: DataSpec) -> str:
    """The content fingerprint of the corpus ``spec`` names
    (:mod:`robostar_data.fingerprint`); trained artefacts record it."""
    from robostar_data import fingerprint as fp

    if spec.source == "synthsign":
        from robostar_data.synth import SynthSign

        kw = {} if spec.n_sentences is None else {"n_sentences": spec.n_sentences}
        return SynthSign(spec.seed, **kw).fingerprint()
    if spec.root is None:
        raise UnknownSourceError(f"source {spec.source!r} needs a root folder (--root)")
    if spec.source == "how2sign":
        return fp.how2sign_fingerprint(spec.root)
    if spec.source == "npz":
        splits = ("train", "val", "test")
        return fp.motions_fingerprint({s: _load_snapshot(Path(spec.root), s) for s in splits})
    raise UnknownSourceError(f"unknown data source {spec.source!r}; expected one of {SOURCES}")


def _load_snapshot(path: Path, split: str) -> list[Motion]:
    try:
        with np.load(path) as f:
            config = json.loads(str(f["config"]))
            texts = config["sentences"][split]
            data, lengths = f[f"{split}_data"], f[f"{split}_lengths"]
    except (OSError, KeyError, ValueError, EOFError) as exc:
        raise UnknownSourceError(f"cannot read split {split!r} of snapshot {path}: {exc}") from None
    if len(texts) != len(lengths) or int(lengths.sum()) != data.shape[0]:
        raise UnknownSourceError(f"snapshot {path} split {split!r} is inconsistent")
    chunks = np.split(data, np.cumsum(lengths)[:-1]) if len(lengths) else []
    fps = float(config.get("fps", layout.DEFAULT_FPS))
    return [
        Motion(c, fps=fps, text=t, name=f"{path.stem}_{split}_{i:05d}")
        for i, (c, t) in enumerate(zip(chunks, texts, strict=True))
    ]


def arrays(motions: list[Motion]) -> list[np.ndarray]:
    """The (T_i, 133) float32 arrays of a list of motions."""
    return [np.asarray(m.data, dtype=np.float32) for m in motions]
