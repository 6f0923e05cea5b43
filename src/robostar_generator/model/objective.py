"""What the next-scale generator is trained to minimise (paper appendix A.3), apart from its
architecture.

:class:`~robostar_generator.model.config.GeneratorConfig` describes the network (as nanoGPT's
``GPTConfig`` does); :class:`Objective` holds the loss weights, the self-conditioning (SC) and
context-corruption (GCC) schedules and the training-time prompt dropouts. The network computes
its training loss with the objective it is given (:class:`~robostar_generator.model.next_scale.
NextScaleGenerator`); a checkpoint records the one it was trained with (``generator.json``:
``"objective"``), and inference reads only ``uncond_prob`` from it (whether classifier-free
guidance has an unconditional model to follow).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from robostar_generator.model.corruption import ContextCorruption
from robostar_generator.model.exceptions import GeneratorConfigError

__all__ = ["Objective"]


@dataclass
class Objective:
    """Loss weights and schedules; every number defaults to the paper's value.

    Attributes:
        length_label_smoothing: epsilon of the length target (paper: 0.02).
        scale_weights: raw per-scale CE weights; ``None`` = :func:`losses.default_scale_weights`.
        part_weights: CE weight per part (paper: 1.0, 0.625, 0.625).
        length_weight, contrastive_weight: lambda_len = 0.20, lambda_con = 0.03.
        contrastive_tau: InfoNCE temperature (0.07).
        contrastive_part_weights: motion embedding mix of part token embeddings (0.2, 0.4, 0.4).
        self_conditioning, context_corruption: switch SC / GCC on (Table 5 ablation).
        sc_max, sc_warmup, sc_ramp: SC schedule rho(s; 0.15, 2000, 6000) [optimizer updates].
        gcc_max, gcc_warmup, gcc_ramp: GCC schedule rho(s; 0.12, 1000, 5000).
        retrieval_dropout: per-sample probability of dropping the cues in training (0.10).
        uncond_prob: per-sample probability of training with an empty prompt and no cues, so
            that classifier-free guidance can be used at inference (0 = off; an extension).
    """

    length_label_smoothing: float = 0.02
    scale_weights: tuple[float, ...] | None = None
    part_weights: tuple[float, float, float] = (1.0, 0.625, 0.625)
    length_weight: float = 0.20
    contrastive_weight: float = 0.03
    contrastive_tau: float = 0.07
    contrastive_part_weights: tuple[float, float, float] = (0.2, 0.4, 0.4)
    # SC / GCC: the paper's schedules are ContextCorruption's defaults (one place for them)
    self_conditioning: bool = ContextCorruption.self_conditioning
    context_corruption: bool = ContextCorruption.context_corruption
    sc_max: float = ContextCorruption.sc_max
    sc_warmup: int = ContextCorruption.sc_warmup
    sc_ramp: int = ContextCorruption.sc_ramp
    gcc_max: float = ContextCorruption.gcc_max
    gcc_warmup: int = ContextCorruption.gcc_warmup
    gcc_ramp: int = ContextCorruption.gcc_ramp
    retrieval_dropout: float = 0.10
    uncond_prob: float = 0.0

    def __post_init__(self) -> None:
        if self.scale_weights is not None:
            self.scale_weights = tuple(float(w) for w in self.scale_weights)
        self.part_weights = tuple(float(w) for w in self.part_weights)
        self.contrastive_part_weights = tuple(float(w) for w in self.contrastive_part_weights)
        for name in ("sc_max", "gcc_max", "retrieval_dropout", "uncond_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise GeneratorConfigError(f"{name}={getattr(self, name)} outside [0, 1]")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def with_schedule_scale(self, scale: float) -> Objective:
        """A copy whose SC and GCC warm-up and ramp lengths are multiplied by ``scale`` [-]
        (short runs: the same schedule shape over fewer updates; a non-zero ramp stays >= 1)."""
        if not scale > 0:
            raise GeneratorConfigError(f"schedule scale must be > 0, got {scale}")
        d = self.to_dict()
        for name in ("sc_warmup", "gcc_warmup"):
            d[name] = round(d[name] * scale)
        for name in ("sc_ramp", "gcc_ramp"):
            d[name] = max(1, round(d[name] * scale)) if d[name] else 0
        return Objective(**d)

    def corruption(self) -> ContextCorruption:
        """The SC / GCC module these switches and schedules describe."""
        names = {f.name for f in fields(ContextCorruption)}
        return ContextCorruption(**{k: v for k, v in self.to_dict().items() if k in names})

    def check_scales(self, num_scales: int) -> None:
        """Raise :class:`GeneratorConfigError` if ``scale_weights`` does not fit the network."""
        if self.scale_weights is not None and len(self.scale_weights) != num_scales:
            raise GeneratorConfigError(
                f"scale_weights {self.scale_weights} must have one weight per scale ({num_scales})"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict (round trip: ``Objective(**obj.to_dict())``)."""
        return asdict(self)
