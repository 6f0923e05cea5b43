"""What the part-wise tokenizer is trained to minimise, apart from its architecture.

:class:`~robostar_generator.tokenizer.config.TokenizerConfig` describes the network and its
quantizer; :class:`TokenizerObjective` the loss weights of
:meth:`~robostar_generator.tokenizer.model.MotionTokenizer.loss`. None of them changes a token
or a decoded frame of a trained tokenizer; a checkpoint records the one it was trained with
(``"objective"`` in its payload).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

from robostar_generator.tokenizer.exceptions import ShapeError

__all__ = ["TokenizerObjective"]


@dataclass
class TokenizerObjective:
    """Loss weights (paper: Smooth-L1 reconstruction + 0.02 commitment, nothing else).

    Attributes:
        commitment_weight: weight of the commitment loss (paper 0.02).
        velocity_weight: weight of a loss on frame differences (paper: none); that loss is
            ``velocity_loss``: "smooth_l1" (quadratic below 1 normalised unit, so a small
            jitter on a still hold costs almost nothing) or "l1" (every jitter costs in
            proportion: holds stay still).
        hold_weight, hold_threshold: an L1 penalty on the reconstruction's frame differences
            where the target holds still (the part's RMS frame difference below
            ``hold_threshold`` normalised units): the decoder otherwise adds a small jitter to
            still holds (paper: none).
        speed_weight: an L1 loss between the reconstruction's and the target's speed (per part
            and frame): a decoder unsure of a movement's direction still moves at its speed
            instead of shrinking it (paper: none).
    """

    commitment_weight: float = 0.02
    velocity_weight: float = 0.0
    velocity_loss: Literal["smooth_l1", "l1"] = "smooth_l1"
    hold_weight: float = 0.0
    hold_threshold: float = 0.005
    speed_weight: float = 0.0

    def __post_init__(self) -> None:
        if self.velocity_loss not in ("smooth_l1", "l1"):
            raise ShapeError(
                f"velocity_loss must be 'smooth_l1' or 'l1', got {self.velocity_loss!r}"
            )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
