"""How2Sign SMPL-X in SOKE's released layout: loader and writer.

Layout (``root`` = the How2Sign folder of the release)::

    {root}/{split}/poses/{NAME}/{NAME}_{i}_3D.pkl          one pickle per frame, i = 0..N-1
    {root}/{split}/re_aligned/how2sign_realigned_{split}_preprocessed_fps.csv

Each pickle is a dict with ``smplx_root_pose`` (3), ``smplx_body_pose`` (63),
``smplx_lhand_pose`` (45), ``smplx_rhand_pose`` (45), ``smplx_jaw_pose`` (3),
``smplx_shape`` (10), ``smplx_expr`` (10) (axis-angle [rad] / coefficients). The CSV (comma
or tab separated) has at least ``SENTENCE_NAME, SENTENCE, START_REALIGNED, END_REALIGNED``
and ``fps``; the official How2Sign split CSVs (no ``fps`` column) load with ``default_fps``.
The split is the folder: ``train``, ``val``, ``test`` (official splits; SynthSign adds ``oov``).

As in SOKE: sentences with ``END_REALIGNED - START_REALIGNED >= 30`` s are dropped, clips
above 24 fps are subsampled to 24 fps by uniform frame selection (frame
``floor(k * N / M)`` for ``M = int(24 * N / fps)`` output frames), clips with fewer than 4
frames are dropped. Frames become the 133-D format by ``layout.from_smplx_params``.

Bad input (unreadable/truncated pickle, missing key, wrong size, NaN, missing frame file,
pose folder without CSV row, CSV row without pose folder, bad CSV value) raises a named
:mod:`data.errors` error naming the file; ``on_error="skip"`` skips the clip instead and
records it in the :class:`LoadReport`.
"""

from __future__ import annotations

import csv
import math
import pickle
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from robostar_core.motion import Motion, layout
from robostar_data.errors import (
    CorruptFileError,
    DataError,
    MissingAnnotationError,
    MissingFileError,
    UnknownSplitError,
)

SPLITS = ("train", "val", "test", "oov")
"""Official How2Sign splits, plus SynthSign's out-of-vocabulary split written in the same layout."""
FRAME_KEYS = {
    "smplx_root_pose": 3,
    "smplx_body_pose": 63,
    "smplx_lhand_pose": 45,
    "smplx_rhand_pose": 45,
    "smplx_jaw_pose": 3,
    "smplx_shape": 10,
    "smplx_expr": 10,
}
CSV_COLUMNS = ("SENTENCE_NAME", "SENTENCE", "START_REALIGNED", "END_REALIGNED", "fps")
TARGET_FPS = layout.DEFAULT_FPS  # [frames/s]
MAX_SECONDS = 30.0  # [s] sentences this long or longer are dropped
MIN_FRAMES = 4
_FRAME_RE = re.compile(r"^(?P<name>.+)_(?P<i>\d+)_3D\.pkl$")


@dataclass
class LoadReport:
    """What :func:`load_split` did.

    Attributes:
        loaded: names of the clips returned.
        skipped: (name or path, reason) of clips skipped for bad input (``on_error="skip"``).
        too_long: names dropped by the 30 s filter.
        too_short: names dropped for having fewer than ``min_frames`` frames.
        excluded: names dropped by the ``exclude`` list.
    """

    loaded: list[str] = field(default_factory=list)
    skipped: list[tuple[str, str]] = field(default_factory=list)
    too_long: list[str] = field(default_factory=list)
    too_short: list[str] = field(default_factory=list)
    excluded: list[str] = field(default_factory=list)

    def summary(self) -> str:
        """One line: counts of each outcome."""
        return (
            f"loaded {len(self.loaded)}, skipped {len(self.skipped)} bad, "
            f"{len(self.too_long)} >= 30 s, {len(self.too_short)} too short, "
            f"{len(self.excluded)} excluded"
        )


@dataclass
class Annotation:
    """One CSV row: sentence name, English text, start/end [s], frame rate [frames/s]."""

    name: str
    text: str
    start: float
    end: float
    fps: float

    @property
    def duration(self) -> float:
        """END_REALIGNED - START_REALIGNED [s]."""
        return self.end - self.start


def default_csv_path(root: str | Path, split: str) -> Path:
    """SOKE's annotation file of ``split``."""
    return Path(root) / split / "re_aligned" / f"how2sign_realigned_{split}_preprocessed_fps.csv"


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise UnknownSplitError(f"unknown How2Sign split {split!r}; expected one of {list(SPLITS)}")


def read_annotations(csv_path: str | Path, *, default_fps: float | None = None) -> list[Annotation]:
    """Parse a How2Sign sentence CSV (comma or tab separated) -> rows in file order.

    Raises:
        MissingFileError: no such file.
        CorruptFileError: missing columns, or a row with a non-numeric / non-finite value.
    """
    path = Path(csv_path)
    if not path.is_file():
        raise MissingFileError(f"annotation CSV not found: {path}")
    text = path.read_text(encoding="utf-8", errors="replace")
    first = text.splitlines()[0] if text else ""
    delimiter = "\t" if first.count("\t") > first.count(",") else ","
    reader = csv.DictReader(text.splitlines(), delimiter=delimiter)
    fields = [f.strip() for f in (reader.fieldnames or [])]
    need = [c for c in CSV_COLUMNS if c != "fps" or default_fps is None]
    missing = [c for c in need if c not in fields]
    if missing:
        raise CorruptFileError(f"{path}: missing columns {missing} (has {fields})")
    rows = []
    for line_no, raw in enumerate(reader, start=2):
        row = {(k or "").strip(): (v or "").strip() for k, v in raw.items()}
        try:
            fps = float(row["fps"]) if row.get("fps") else float(default_fps)  # type: ignore[arg-type]
            ann = Annotation(
                name=row["SENTENCE_NAME"],
                text=row["SENTENCE"],
                start=float(row["START_REALIGNED"]),
                end=float(row["END_REALIGNED"]),
                fps=fps,
            )
        except (TypeError, ValueError):
            raise CorruptFileError(f"{path}, line {line_no}: bad numeric value in {row}") from None
        if (
            not ann.name
            or not all(math.isfinite(v) for v in (ann.start, ann.end, ann.fps))
            or ann.fps <= 0
        ):
            raise CorruptFileError(f"{path}, line {line_no}: invalid row {row}")
        rows.append(ann)
    return rows


def read_frame(path: str | Path) -> np.ndarray:
    """One per-frame pickle -> (179,) float32 SMPL-X frame (root, body, hands, jaw, shape, expr).

    Raises:
        CorruptFileError: unreadable/truncated pickle, not a dict, missing key, wrong size, NaN.
    """
    path = Path(path)
    try:
        with path.open("rb") as f:
            d = pickle.load(f)
    except Exception as exc:  # truncated/corrupt pickles raise many different errors
        raise CorruptFileError(f"cannot unpickle {path}: {type(exc).__name__}: {exc}") from None
    if not isinstance(d, dict):
        raise CorruptFileError(
            f"{path}: expected a dict of SMPL-X parameters, got {type(d).__name__}"
        )
    parts = []
    for key, size in FRAME_KEYS.items():
        if key not in d:
            raise CorruptFileError(f"{path}: missing key {key!r} (has {sorted(d)})")
        try:
            v = np.asarray(d[key], dtype=np.float32).reshape(-1)
        except (TypeError, ValueError):
            raise CorruptFileError(f"{path}: {key!r} is not numeric") from None
        if v.size != size:
            raise CorruptFileError(f"{path}: {key!r} has {v.size} values, expected {size}")
        parts.append(v)
    frame = np.concatenate(parts)
    if not np.isfinite(frame).all():
        raise CorruptFileError(f"{path}: NaN or inf in the SMPL-X parameters")
    return frame


def frames_to_motion_array(raw: np.ndarray) -> np.ndarray:
    """(T, 179) raw SMPL-X frames -> (T, 133) (drops root, body joints 1-11 and shape)."""
    return layout.from_smplx_params(
        body_pose=raw[:, 3:66],
        lhand_pose=raw[:, 66:111],
        rhand_pose=raw[:, 111:156],
        jaw_pose=raw[:, 156:159],
        expression=raw[:, 169:179],
    )


def subsample_indices(n_frames: int, fps: float, target_fps: float = TARGET_FPS) -> np.ndarray:
    """SOKE's frame selection: all frames if ``fps <= target``, else ``floor(k * N / M)``."""
    if fps <= target_fps:
        return np.arange(n_frames)
    count = int(target_fps * n_frames / fps)
    if count <= 0:
        return np.zeros(0, dtype=np.int64)
    step = n_frames / count
    return np.floor(np.arange(count) * step).astype(np.int64)


def _clip_frames(folder: Path, name: str) -> list[Path]:
    files = [p for p in folder.iterdir() if p.suffix == ".pkl"]
    index = {}
    for p in files:
        m = _FRAME_RE.match(p.name)
        if m is None or m.group("name") != name:
            raise CorruptFileError(f"{p}: not a frame of clip {name!r} ({name}_<i>_3D.pkl)")
        index[int(m.group("i"))] = p
    missing = [i for i in range(len(index)) if i not in index]
    if missing:
        raise CorruptFileError(
            f"{folder}: frame files {[f'{name}_{i}_3D.pkl' for i in missing[:5]]} are missing"
        )
    return [index[i] for i in range(len(index))]


def load_clip(folder: str | Path, ann: Annotation, *, target_fps: float = TARGET_FPS) -> Motion:
    """Load one clip folder with its annotation -> :class:`Motion` at <= ``target_fps``."""
    folder = Path(folder)
    frames = _clip_frames(folder, ann.name)
    keep = subsample_indices(len(frames), ann.fps, target_fps)
    if len(keep) == 0:
        raise CorruptFileError(f"{folder}: no frames")
    raw = np.stack([read_frame(frames[i]) for i in keep])
    # subsampling keeps int(24 N / fps) frames of an N-frame clip: the rate is then 24 fps
    fps = target_fps if ann.fps > target_fps else ann.fps
    return Motion(frames_to_motion_array(raw), fps=fps, text=ann.text, name=ann.name)


def load_split(
    root: str | Path,
    split: str,
    *,
    on_error: Literal["raise", "skip"] = "raise",
    csv_path: str | Path | None = None,
    default_fps: float | None = None,
    max_seconds: float = MAX_SECONDS,
    min_frames: int = MIN_FRAMES,
    target_fps: float = TARGET_FPS,
    exclude: Iterable[str] = (),
    report: LoadReport | None = None,
    progress: bool = False,
) -> list[Motion]:
    """Load one official split in SOKE's layout -> list of :class:`Motion` (CSV order).

    Args:
        root: the release folder holding ``{split}/poses`` and ``{split}/re_aligned``.
        split: "train", "val" or "test".
        on_error: "raise" (default) or "skip" bad clips (recorded in ``report``).
        csv_path: annotation CSV (default :func:`default_csv_path`).
        default_fps: frame rate for CSVs without an ``fps`` column [frames/s].
        max_seconds: drop sentences with END - START >= this [s] (SOKE: 30).
        min_frames: drop clips with fewer frames after subsampling (SOKE: 4).
        target_fps: subsample clips above this rate (SOKE: 24).
        exclude: sentence names to leave out (e.g. SOKE's list of bad How2Sign clips).
        report: filled with what was loaded / skipped / filtered.
        progress: show a tqdm bar.
    """
    _check_split(split)
    if on_error not in ("raise", "skip"):
        raise DataError(f"on_error must be 'raise' or 'skip', got {on_error!r}")
    report = report if report is not None else LoadReport()
    pose_root = Path(root) / split / "poses"
    if not pose_root.is_dir():
        raise MissingFileError(f"pose folder not found: {pose_root}")
    anns = read_annotations(csv_path or default_csv_path(root, split), default_fps=default_fps)
    excluded = set(exclude)
    names = {a.name for a in anns}
    for folder in sorted(p for p in pose_root.iterdir() if p.is_dir()):
        if folder.name not in names:
            err = MissingAnnotationError(f"pose folder {folder} has no row in the annotation CSV")
            if on_error == "raise":
                raise err
            report.skipped.append((str(folder), str(err)))
    items: Sequence[Annotation] = anns
    if progress:
        from tqdm import tqdm

        items = tqdm(anns, desc=f"how2sign {split}", unit="clip")
    out = []
    for ann in items:
        if ann.name in excluded:
            report.excluded.append(ann.name)
            continue
        if ann.duration >= max_seconds:
            report.too_long.append(ann.name)
            continue
        folder = pose_root / ann.name
        try:
            if not folder.is_dir():
                raise MissingAnnotationError(
                    f"CSV row {ann.name!r} has no pose folder (expected {folder})"
                )
            motion = load_clip(folder, ann, target_fps=target_fps)
        except DataError as err:
            if on_error == "raise":
                raise
            report.skipped.append((ann.name, str(err)))
            continue
        if motion.n_frames < min_frames:
            report.too_short.append(ann.name)
            continue
        out.append(motion)
        report.loaded.append(ann.name)
    return out


def write_split(
    root: str | Path,
    split: str,
    motions: Iterable[Motion],
    *,
    csv_path: str | Path | None = None,
    progress: bool = False,
) -> Path:
    """Write motions in SOKE's layout (per-frame pickles + CSV); returns the CSV path.

    Root and body joints 1-11 and the shape are written as zeros; ``START_REALIGNED`` is 0
    and ``END_REALIGNED`` the duration [s]. Motion names must be unique, non-empty and
    usable as folder names.
    """
    _check_split(split)
    pose_root = Path(root) / split / "poses"
    pose_root.mkdir(parents=True, exist_ok=True)
    csv_path = Path(csv_path) if csv_path else default_csv_path(root, split)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    seen: set[str] = set()
    items: Iterable[Motion] = motions
    if progress:
        from tqdm import tqdm

        items = tqdm(motions, desc=f"write {split}", unit="clip")
    with csv_path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for m in items:
            if not m.name or "/" in m.name or m.name in seen:
                raise DataError(f"motion name {m.name!r} is empty, not a folder name, or repeated")
            seen.add(m.name)
            folder = pose_root / m.name
            folder.mkdir(exist_ok=True)
            p = layout.to_smplx_params(m.data)
            for i in range(m.n_frames):
                frame = {
                    "smplx_root_pose": p["root_pose"][i],
                    "smplx_body_pose": p["body_pose"][i],
                    "smplx_lhand_pose": p["lhand_pose"][i],
                    "smplx_rhand_pose": p["rhand_pose"][i],
                    "smplx_jaw_pose": p["jaw_pose"][i],
                    "smplx_shape": np.zeros(10, np.float32),
                    "smplx_expr": p["expression"][i],
                }
                with (folder / f"{m.name}_{i}_3D.pkl").open("wb") as fp:
                    pickle.dump(frame, fp, protocol=4)
            writer.writerow([m.name, m.text, 0.0, f"{m.duration:.4f}", m.fps])
    return csv_path


def load_split_cached(
    root: str | Path, split: str, cache_path: str | Path, **kwargs: object
) -> list[Motion]:
    """:func:`load_split` through a single-file npz cache (:mod:`data.cache`).

    Loads ``cache_path`` if it exists, else loads the split (``kwargs`` as for
    :func:`load_split`) and writes the cache. Delete the file after changing options.
    """
    from robostar_data.motion_file import read_motion_file, write_motion_file

    cache_path = Path(cache_path)
    if cache_path.is_file():
        return read_motion_file(cache_path)
    motions = load_split(root, split, **kwargs)  # type: ignore[arg-type]
    write_motion_file(cache_path, motions)
    return motions
