"""Part-wise motion tokenizers (FSQ and a VQ-VAE variant) and the multi-scale token pyramid.

Paper sec. 3.1 / appendix A.1, A.3. Public entry points:

- :class:`FSQ` (``fsq.py``): finite scalar quantizer, body (4,4,6)=96, hands (4,6,8)=192;
- :func:`scale_lengths`, :func:`build_pyramid`, :class:`TokenPyramid` (``pyramid.py``).
"""

from __future__ import annotations

from .exceptions import (
    CheckpointError,
    EmptyBatchError,
    LevelsError,
    NonFiniteInputError,
    OffGridCodeError,
    ShapeError,
    TokenIndexError,
    TokenizerError,
)
from .fsq import BODY_LEVELS, FSQ, HAND_LEVELS
from .pyramid import DEFAULT_DIVISORS, TokenPyramid, build_pyramid, pool_intervals, scale_lengths

__all__ = [
    "BODY_LEVELS",
    "DEFAULT_DIVISORS",
    "FSQ",
    "HAND_LEVELS",
    "CheckpointError",
    "EmptyBatchError",
    "LevelsError",
    "NonFiniteInputError",
    "OffGridCodeError",
    "ShapeError",
    "TokenIndexError",
    "TokenPyramid",
    "TokenizerError",
    "build_pyramid",
    "pool_intervals",
    "scale_lengths",
]
