"""The shape of a token pyramid (paper sec. 3.2, appendix A.1).

A sentence whose finest scale holds ``L_M`` tokens has, at scale ``m`` with temporal divisor
``d_m`` (coarse -> fine: strictly decreasing positive integers ending in 1),
``L_m = max(1, ceil(L_M / d_m))`` tokens. One definition for the tokenizer's pyramid, the
generator, its token stream and the check of a ``SignTokens`` message.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from robostar_core.errors import RobostarCoreError

__all__ = ["DEFAULT_DIVISORS", "PyramidError", "check_divisors", "scale_lengths"]

DEFAULT_DIVISORS: tuple[int, ...] = (8, 4, 2, 1)
"""The paper's four scales (appendix A.1)."""


class PyramidError(RobostarCoreError, ValueError):
    """Divisors that do not make a pyramid, or a finest length below 1; names the value."""


def check_divisors(divisors: Sequence[int]) -> tuple[int, ...]:
    """``divisors`` as a tuple, checked: non-empty, strictly decreasing positive ints, last 1.

    Raises:
        PyramidError: otherwise.
    """
    divs = tuple(divisors)
    ok = (
        len(divs) > 0
        and all(isinstance(d, int) and not isinstance(d, bool) and d >= 1 for d in divs)
        and all(a > b for a, b in itertools.pairwise(divs))
        and divs[-1] == 1
    )
    if not ok:
        raise PyramidError(
            f"divisors must be strictly decreasing positive ints ending in 1, got {divs!r}"
        )
    return divs


def scale_lengths(L_M: int, divisors: Sequence[int] = DEFAULT_DIVISORS) -> list[int]:
    """``L_m = max(1, ceil(L_M / d_m))`` per scale [tokens], coarsest first.

    Raises:
        PyramidError: bad divisors (:func:`check_divisors`) or ``L_M < 1`` (an empty
            sentence has no pyramid).
    """
    divs = check_divisors(divisors)
    if int(L_M) < 1:
        raise PyramidError(f"finest length L_M must be >= 1, got {L_M}")
    return [max(1, -(-int(L_M) // d)) for d in divs]
