"""What the simulator and the hardware bridge both are: one robot interface.

The simulator node and the bridge node are interchangeable behind the same topics; in
Python, :class:`~robostar_sim.sim.G1Sim` (MuJoCo) and :class:`~robostar_sim.bridge.G1Bridge`
(the real G1 over DDS) both implement :class:`RobotInterface`: queue joint references, advance
one control step, report the measured joint state as a :class:`JointStateSample`. numpy
only, so the bridge loads it without MuJoCo.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["JointStateSample", "RobotInterface"]


@dataclass(frozen=True)
class JointStateSample:
    """Measured joint state.

    Attributes:
        stamp: Time of the measurement [s] (simulation time; for the bridge, the clock time
            at which the robot's latest state arrived).
        names: Joint names, in the order of the vectors.
        position: [rad], shape (n,).
        velocity: [rad/s], shape (n,).
        effort: Joint torque [N·m], shape (n,) (applied in simulation, estimated on the robot).
    """

    stamp: float
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@runtime_checkable
class RobotInterface(Protocol):
    """A robot that follows a joint-reference stream (the simulator or the real G1)."""

    @property
    def names(self) -> tuple[str, ...]:
        """Actuated joint names, in the order of every command vector."""
        ...

    def add_reference(
        self,
        stamp: float,
        names: Sequence[str],
        positions: Sequence[float] | np.ndarray,
        velocities: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        """Queue a joint reference stamped ``stamp`` [s] (positions [rad], velocities
        [rad/s]); clamping and staleness are the implementation's safety duty."""
        ...

    def step(self, now: float) -> object:
        """One control step at time ``now`` [s] on the clock of the reference stamps."""
        ...

    def joint_state(self) -> JointStateSample:
        """The measured joint state now (joints not yet measured are left out)."""
        ...
