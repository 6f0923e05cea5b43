"""The ``Motion`` container: a (T, 133) SMPL-X pose sequence at a stated frame rate."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.errors import (
    EmptyMotionError,
    InvalidFpsError,
    MotionShapeError,
    NonFiniteMotionError,
)


def check_motion_array(data: np.ndarray, *, what: str = "motion") -> np.ndarray:
    """Validate and convert a motion array; returns a C-contiguous float32 (T, 133) copy-or-view.

    Raises:
        MotionShapeError: not 2-D or last dimension is not 133.
        EmptyMotionError: zero frames.
        NonFiniteMotionError: NaN or inf anywhere (the message names the first bad frame/dim).
    """
    arr = np.asarray(data)
    if arr.ndim != 2 or arr.shape[1] != layout.DIM:
        raise MotionShapeError(f"{what} must have shape (T, {layout.DIM}), got {arr.shape}")
    if arr.shape[0] == 0:
        raise EmptyMotionError(f"{what} has no frames (shape {arr.shape})")
    arr = np.ascontiguousarray(arr, dtype=np.float32)
    finite = np.isfinite(arr)
    if not finite.all():
        t, d = np.argwhere(~finite)[0]
        raise NonFiniteMotionError(
            f"{what} has {int((~finite).sum())} non-finite values (first at frame {t}, "
            f"dim {d}: {arr[t, d]})"
        )
    return arr


def check_fps(fps: float) -> float:
    """Return ``fps`` as float; raise :class:`InvalidFpsError` unless finite and > 0 [frames/s]."""
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise InvalidFpsError(f"fps must be a positive number, got {fps!r}") from None
    if not np.isfinite(value) or value <= 0.0:
        raise InvalidFpsError(f"fps must be a finite positive number, got {fps!r}")
    return value


@dataclass
class Motion:
    """A sign motion in the project's one format.

    Attributes:
        data: (T, 133) float32 SMPL-X axis-angle [rad] + expression (see ``layout``), T >= 1.
        fps: frame rate [frames/s], finite and > 0.
        text: the spoken-language sentence (or word) the motion signs; may be empty.
        name: an identifier (e.g. How2Sign ``SENTENCE_NAME``); may be empty.

    ``data`` is validated and converted to C-contiguous float32 on construction.
    """

    data: np.ndarray
    fps: float = layout.DEFAULT_FPS
    text: str = ""
    name: str = field(default="")

    def __post_init__(self) -> None:
        what = f"motion {self.name!r}" if self.name else "motion"
        self.data = check_motion_array(self.data, what=what)
        self.fps = check_fps(self.fps)
        self.text = str(self.text)
        self.name = str(self.name)

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.data.shape[0])

    @property
    def duration(self) -> float:
        """Duration T / fps [s]."""
        return self.n_frames / self.fps

    def parts(self) -> dict[str, np.ndarray]:
        """The three part streams ``{body: (T,43), left_hand: (T,45), right_hand: (T,45)}``."""
        return layout.split_parts(self.data)

    def __len__(self) -> int:
        return self.n_frames

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Motion):
            return NotImplemented
        return (
            self.fps == other.fps
            and self.text == other.text
            and self.name == other.name
            and self.data.shape == other.data.shape
            and bool(np.array_equal(self.data, other.data))
        )

    __hash__ = None  # type: ignore[assignment]  # mutable container
