"""Token files: a dataset split as multi-scale part tokens, one ``.npz`` per split.

Layout (N sequences, scales m = 0..M-1 coarsest first, parts ``body``/``left_hand``/``right_hand``):

| key                   | shape / dtype      | content                                         |
|-----------------------|--------------------|-------------------------------------------------|
| ``format``            | () str             | ``robostar-tokens-v1``                          |
| ``divisors``          | (M,) int64         | temporal divisors, e.g. (8, 4, 2, 1)            |
| ``s{m}_lengths``      | (N,) int64         | token count of each sequence at scale m         |
| ``s{m}_{part}``       | (sum lengths,) int16 | ids of all sequences at scale m, concatenated |
| ``vocab_{part}``      | () int64           | K_p; ids are 0-based in [0, K_p)                |
| ``names``, ``texts``  | (N,) str           | Motion.name and Motion.text                     |
| ``frames``            | (N,) int64         | original frame count of each motion             |
| ``fps``               | () float64         | frame rate [frames/s]                           |
| ``tokenizer_sha256``  | () str             | sha256 of the tokenizer checkpoint used         |
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robostar_core.motion import layout

from .exceptions import CheckpointError, ShapeError
from .model import MotionTokenizer
from .pyramid import DEFAULT_DIVISORS, build_pyramid

__all__ = [
    "TOKEN_FILE_FORMAT",
    "TokenFile",
    "read_token_file",
    "tokenize_motions",
    "write_token_file",
]

TOKEN_FILE_FORMAT = "robostar-tokens-v1"


@dataclass
class TokenFile:
    """A split's multi-scale tokens, unpacked per sequence.

    Attributes:
        scales: per sequence, per scale ``{part: int64 (L_m,)}`` (coarsest first).
        divisors, names, texts, frames, fps, vocab_sizes, tokenizer_sha256: see module table.
    """

    scales: list[list[dict[str, np.ndarray]]]
    divisors: tuple[int, ...]
    names: list[str]
    texts: list[str]
    frames: np.ndarray
    fps: float
    vocab_sizes: dict[str, int]
    tokenizer_sha256: str

    def __len__(self) -> int:
        return len(self.scales)


def write_token_file(
    path: str | Path,
    scales: Sequence[Sequence[dict[str, np.ndarray]]],
    *,
    divisors: Sequence[int],
    names: Sequence[str],
    texts: Sequence[str],
    frames: Sequence[int],
    fps: float,
    vocab_sizes: dict[str, int],
    tokenizer_sha256: str,
) -> Path:
    """Write per-sequence pyramids ``scales[i][m][part]`` to ``path`` (see module table)."""
    n = len(scales)
    if not (len(names) == len(texts) == len(frames) == n):
        raise ShapeError(
            f"{n} sequences but {len(names)} names / {len(texts)} texts / "
            f"{len(frames)} frame counts"
        )
    M = len(divisors)
    out: dict[str, np.ndarray] = {
        "format": np.array(TOKEN_FILE_FORMAT),
        "divisors": np.asarray(divisors, dtype=np.int64),
        "names": np.asarray(list(names), dtype=str),
        "texts": np.asarray(list(texts), dtype=str),
        "frames": np.asarray(frames, dtype=np.int64),
        "fps": np.float64(fps),
        "tokenizer_sha256": np.array(tokenizer_sha256),
    }
    for p in layout.PARTS:
        out[f"vocab_{p}"] = np.int64(vocab_sizes[p])
    for m in range(M):
        lens = []
        for i, seq in enumerate(scales):
            if len(seq) != M:
                raise ShapeError(f"sequence {i} has {len(seq)} scales, expected {M}")
            ls = {len(seq[m][p]) for p in layout.PARTS}
            if len(ls) != 1:
                raise ShapeError(f"sequence {i} scale {m}: parts differ in length {sorted(ls)}")
            lens.append(ls.pop())
        out[f"s{m}_lengths"] = np.asarray(lens, dtype=np.int64)
        for p in layout.PARTS:
            cat = [np.asarray(seq[m][p]) for seq in scales]
            out[f"s{m}_{p}"] = (np.concatenate(cat) if cat else np.zeros(0)).astype(np.int16)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **out)
    return path


def read_token_file(path: str | Path) -> TokenFile:
    """Read a file written by :func:`write_token_file` (raises CheckpointError when corrupt)."""
    path = Path(path)
    try:
        with np.load(path) as f:
            if str(f["format"]) != TOKEN_FILE_FORMAT:
                raise CheckpointError(f"{path} is not a {TOKEN_FILE_FORMAT} file")
            divisors = tuple(int(d) for d in f["divisors"])
            n = len(f["names"])
            scales: list[list[dict[str, np.ndarray]]] = [[] for _ in range(n)]
            for m in range(len(divisors)):
                cuts = np.cumsum(f[f"s{m}_lengths"])[:-1]
                per_part = {
                    p: np.split(f[f"s{m}_{p}"].astype(np.int64), cuts) for p in layout.PARTS
                }
                for i in range(n):
                    scales[i].append({p: per_part[p][i] for p in layout.PARTS})
            return TokenFile(
                scales=scales,
                divisors=divisors,
                names=[str(s) for s in f["names"]],
                texts=[str(s) for s in f["texts"]],
                frames=f["frames"].astype(np.int64),
                fps=float(f["fps"]),
                vocab_sizes={p: int(f[f"vocab_{p}"]) for p in layout.PARTS},
                tokenizer_sha256=str(f["tokenizer_sha256"]),
            )
    except (OSError, KeyError, ValueError) as exc:
        raise CheckpointError(f"cannot read token file {path}: {exc}") from None


def tokenize_motions(
    tokenizer: MotionTokenizer,
    motions: Sequence[np.ndarray],
    *,
    divisors: Sequence[int] = DEFAULT_DIVISORS,
    batch_size: int = 64,
    progress: bool = False,
) -> list[list[dict[str, np.ndarray]]]:
    """Encode raw (T_i, 133) motions and build their pyramids: ``[i][m][part] -> (L_m,)``."""
    from tqdm.auto import tqdm

    out: list[list[dict[str, np.ndarray]]] = []
    starts = range(0, len(motions), batch_size)
    for s in tqdm(starts, disable=not progress, desc="tokenize", unit="batch"):
        chunk = [np.asarray(m, dtype=np.float32) for m in motions[s : s + batch_size]]
        T = max(m.shape[0] for m in chunk)
        data = np.zeros((len(chunk), T, layout.DIM), dtype=np.float32)
        for i, m in enumerate(chunk):
            data[i, : m.shape[0]] = m
        tokens, L = tokenizer.encode(data, [m.shape[0] for m in chunk])
        pyr = build_pyramid(tokens, L, tokenizer.quantizers, divisors)
        for b in range(len(chunk)):
            out.append([{p: t.cpu().numpy() for p, t in sc.items()} for sc in pyr.sample(b)])
    return out
