"""The core's error base, and the errors several stages share (one class per concept).

Every error raised by :mod:`robostar_core` derives from :class:`RobostarCoreError`; each
module keeps its named subclasses beside the code that raises them (``MotionError`` in
``motion/errors.py``, ``InvalidMessageError`` in ``interfaces.py``, ``PyramidError`` in
``pyramid.py``, ``ParameterError`` in ``params.py``, ``BagError`` in ``bag.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["RobostarCoreError", "UnknownJointError"]


class RobostarCoreError(Exception):
    """Base class of every error raised by ``robostar_core``."""


class UnknownJointError(RobostarCoreError, KeyError):
    """A joint or landmark name that the robot model or the skeleton does not have.

    The one class for it: the core's robot description and skeleton, the simulator and the
    retargeter raise this same class (``robostar_sim.exceptions`` and
    ``robostar_retarget.errors`` re-export it).
    """

    def __init__(self, name: str, known: Sequence[str] = (), *, hint: str = "") -> None:
        known = tuple(known)
        preview = ", ".join(known[:8]) + (", ..." if len(known) > 8 else "")
        message = f"unknown joint {name!r}"
        if known:
            message += f"; {len(known)} known: {preview}"
        if hint:
            message += f": {hint}"
        super().__init__(message)
        self.name = name
        self.known = known

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])
