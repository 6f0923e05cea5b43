"""The retargeter's output: a joint reference trajectory, and its report."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Final

import numpy as np

from robostar_retarget.errors import TargetShapeError, UnknownJointError

DROPPED_CHANNELS: Final = (
    "jaw (dims 120:123): the robot has no jaw",
    "expression (dims 123:133): the robot has no face",
)


@dataclass
class RetargetReport:
    """What happened while retargeting T frames (sides ordered left, right).

    Attributes:
        n_frames: T.
        nan_frames: frames whose input was non-finite; the last valid pose was held.
        qp_failures: (frame, message) of arm QP failures; the previous solution was kept.
        unreachable_frames: valid frames whose elbow or wrist residual exceeded the
            configured tolerance (solved as well as possible, clamped, residual reported).
        elbow_error, wrist_error: (T, 2) position residuals of the output trajectory against
            the morphology-mapped targets [m] (NaN on non-finite input frames).
        wrist_orientation_error: (T, 2) geodesic wrist orientation residuals [rad].
        hand_tip_error: (T, 2, 5) fingertip residuals after palm normalisation [m], or None.
        iterations: (T,) arm QP iterations per frame.
        hands: per side, whether the hand was retargeted (False: no hand in the model, or
            hands disabled).
        dropped_channels: motion channels the robot cannot perform (face), not retargeted.
    """

    n_frames: int
    nan_frames: list[int] = field(default_factory=list)
    qp_failures: list[tuple[int, str]] = field(default_factory=list)
    unreachable_frames: list[int] = field(default_factory=list)
    elbow_error: np.ndarray | None = None
    wrist_error: np.ndarray | None = None
    wrist_orientation_error: np.ndarray | None = None
    hand_tip_error: np.ndarray | None = None
    iterations: np.ndarray | None = None
    hands: dict[str, bool] = field(default_factory=dict)
    dropped_channels: tuple[str, ...] = DROPPED_CHANNELS

    def summary(self) -> dict[str, float | int | list[str]]:
        """Scalar summary: mean residuals in Table 6 units (cm, deg) and counts."""

        def mean(x: np.ndarray | None, scale: float) -> float:
            if x is None or not np.isfinite(x).any():
                return float("nan")
            return float(np.nanmean(x) * scale)

        return {
            "frames": self.n_frames,
            "elbow_cm": mean(self.elbow_error, 100.0),
            "wrist_cm": mean(self.wrist_error, 100.0),
            "wrist_orientation_deg": mean(self.wrist_orientation_error, 180.0 / np.pi),
            "fingertip_cm": mean(self.hand_tip_error, 100.0),
            "nan_frames": len(self.nan_frames),
            "qp_failures": len(self.qp_failures),
            "unreachable_frames": len(self.unreachable_frames),
            "mean_iterations": mean(self.iterations, 1.0),
            "dropped_channels": list(self.dropped_channels),
        }


@dataclass
class JointTrajectory:
    """Joint reference trajectory at the motion frame rate.

    Attributes:
        names: (n,) joint names (the robot spec's order).
        positions: (T, n) joint positions within limits [rad].
        velocities: (T, n) joint velocities [rad/s].
        fps: frame rate [frames/s].
        report: what happened while retargeting.
    """

    names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    fps: float
    report: RetargetReport

    def __post_init__(self) -> None:
        self.names = tuple(self.names)
        n = len(self.names)
        for what, arr in (("positions", self.positions), ("velocities", self.velocities)):
            if arr.ndim != 2 or arr.shape[1] != n:
                raise TargetShapeError(f"{what} must have shape (T, {n}), got {arr.shape}")
        if self.positions.shape != self.velocities.shape:
            raise TargetShapeError(
                f"positions {self.positions.shape} and velocities {self.velocities.shape} differ"
            )

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.positions.shape[0])

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return self.n_frames / self.fps

    def column(self, name: str) -> np.ndarray:
        """(T,) positions of joint ``name`` [rad]."""
        try:
            return self.positions[:, self.names.index(name)]
        except ValueError:
            raise UnknownJointError(name, self.names) from None
