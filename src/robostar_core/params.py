"""One way for every node to declare its parameters: described, constrained, read-only.

Each node lists its parameters as ``{name: Param(default, description, ...)}`` and calls
:func:`declare_parameters` once in its constructor. Every parameter is **read-only**: the
nodes read them once to build their stage, so ``ros2 param set`` is refused instead of being
accepted and silently ignored. Constraints (``positive``, ``min`` / ``max``, ``choices``) are
checked at start-up with an error that names the parameter, and are written into the
descriptor, so ``ros2 param describe`` shows them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from robostar_core.errors import RobostarCoreError

__all__ = ["Param", "ParameterError", "declare_parameters"]


class ParameterError(RobostarCoreError, ValueError):
    """A parameter value outside its declared constraints."""


@dataclass(frozen=True)
class Param:
    """A node parameter.

    Attributes:
        default: Default value; its type is the parameter's type.
        description: One line for ``ros2 param describe``, units in brackets.
        positive: The value must be > 0.
        min, max: Inclusive bounds.
        choices: The allowed values.
    """

    default: Any
    description: str
    positive: bool = False
    min: float | None = None
    max: float | None = None
    choices: tuple[Any, ...] | None = None

    def constraints(self) -> str:
        parts = []
        if self.positive:
            parts.append("> 0")
        if self.min is not None:
            parts.append(f">= {self.min}")
        if self.max is not None:
            parts.append(f"<= {self.max}")
        if self.choices is not None:
            parts.append("one of " + ", ".join(map(str, self.choices)))
        return "; ".join(parts)

    def check(self, name: str, value: Any) -> None:
        """Raise :class:`ParameterError` naming ``name`` if ``value`` breaks a constraint."""
        bad = (
            (self.positive and not float(value) > 0)
            or (self.min is not None and not float(value) >= self.min)
            or (self.max is not None and not float(value) <= self.max)
            or (self.choices is not None and value not in self.choices)
        )
        if bad:
            raise ParameterError(f"parameter {name}={value!r} must be {self.constraints()}")


def declare_parameters(node: Any, params: Mapping[str, Param]) -> dict[str, Any]:
    """Declare ``params`` on an rclpy ``node`` (read-only) and return their checked values.

    Raises:
        ParameterError: a value (default or ``-p name:=value`` override) breaks its
            constraints, or has the wrong type.
    """
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    values: dict[str, Any] = {}
    for name, p in params.items():
        descriptor = ParameterDescriptor(
            description=p.description, read_only=True, additional_constraints=p.constraints()
        )
        try:
            value = node.declare_parameter(name, p.default, descriptor).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            raise ParameterError(f"parameter {name}: {exc}") from None
        p.check(name, value)
        values[name] = value
    return values
