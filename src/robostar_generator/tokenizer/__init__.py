"""Part-wise motion tokenizers (FSQ and a VQ-VAE variant) and the multi-scale token pyramid.

Paper sec. 3.1 / appendix A.1, A.3. Public entry points:

- :class:`FSQ` (``fsq.py``): finite scalar quantizer, body (4,4,6)=96, hands (4,6,8)=192;
- :class:`EMAVectorQuantizer` (``vq.py``): the VQ-VAE variant's EMA codebook;
- :class:`TokenizerConfig` (``config.py``), :class:`MotionTokenizer` / :class:`PartTokenizer`
  (``model.py``): raw (B, T, 133) motion <-> finest tokens ``{part: (B, ceil(T/4))}``;
- :class:`StreamingDecoder` (``streaming.py``): token prefixes -> final motion frames;
- :func:`scale_lengths`, :func:`build_pyramid`, :class:`TokenPyramid` (``pyramid.py``).
"""

from __future__ import annotations

from .config import TokenizerConfig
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
from .model import MotionTokenizer, PartTokenizer, fit_normalizer, token_lengths
from .objective import TokenizerObjective
from .pyramid import DEFAULT_DIVISORS, TokenPyramid, build_pyramid, pool_intervals, scale_lengths
from .streaming import StreamingDecoder
from .vq import EMAVectorQuantizer

__all__ = [
    "BODY_LEVELS",
    "DEFAULT_DIVISORS",
    "FSQ",
    "HAND_LEVELS",
    "CheckpointError",
    "EMAVectorQuantizer",
    "EmptyBatchError",
    "LevelsError",
    "MotionTokenizer",
    "NonFiniteInputError",
    "OffGridCodeError",
    "PartTokenizer",
    "ShapeError",
    "StreamingDecoder",
    "TokenIndexError",
    "TokenPyramid",
    "TokenizerConfig",
    "TokenizerError",
    "TokenizerObjective",
    "build_pyramid",
    "fit_normalizer",
    "pool_intervals",
    "scale_lengths",
    "token_lengths",
]
