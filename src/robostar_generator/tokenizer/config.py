"""Configuration of the part-wise motion tokenizer (paper appendix A.3, "Optimization details")."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any, Literal

from robostar_core.motion import layout

from .exceptions import CheckpointError, ShapeError
from .fsq import BODY_LEVELS, HAND_LEVELS

__all__ = ["TokenizerConfig"]


@dataclass
class TokenizerConfig:
    """Architecture and quantizer of the three part tokenizers (the loss weights they are
    trained with are :class:`~robostar_generator.tokenizer.objective.TokenizerObjective`).

    The default is sized for CPU training here; :meth:`paper` is the paper's configuration.
    """

    width: int = 128  # channels of every conv layer (paper 512)
    latent_dim: int = 128  # C, encoder output / decoder input channels (paper 512)
    depth: int = 3  # residual blocks per stage (paper 3)
    dilation_growth: int = 3  # residual block i uses dilation growth**i
    down_stages: int = 2  # x2 temporal down/upsampling stages -> 2**stages compression (paper 2)
    causal_decoder: bool = False  # decoder residual stacks see only the past (lookahead 3 tokens)
    hold_gate: bool = False  # decoder output through the hold recurrence (tokenizer.hold_gate)
    quantizer: Literal["fsq", "vq"] = "fsq"
    body_levels: tuple[int, ...] = BODY_LEVELS  # FSQ levels, K = 96
    hand_levels: tuple[int, ...] = HAND_LEVELS  # FSQ levels, K = 192
    vq_dim: int = 32  # VQ code dimension; VQ codebook sizes match FSQ's K per part
    vq_decay: float = 0.99  # EMA decay of the VQ codebook
    vq_restart_dead: bool = True  # re-seed VQ codes that fall out of use
    fps: float = layout.DEFAULT_FPS  # frame rate the tokenizer was trained at [frames/s]
    extra: dict[str, Any] = field(default_factory=dict)  # free-form provenance (data, seed)

    def __post_init__(self) -> None:
        self.body_levels = tuple(int(n) for n in self.body_levels)
        self.hand_levels = tuple(int(n) for n in self.hand_levels)
        for name in ("width", "latent_dim", "depth", "dilation_growth", "down_stages", "vq_dim"):
            if int(getattr(self, name)) < 1:
                raise ShapeError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.quantizer not in ("fsq", "vq"):
            raise ShapeError(f"quantizer must be 'fsq' or 'vq', got {self.quantizer!r}")

    @classmethod
    def paper(cls, **overrides: Any) -> TokenizerConfig:
        """Paper configuration: width and latent 512, depth 3, two x2 stages."""
        return cls(**{"width": 512, "latent_dim": 512, "depth": 3, "down_stages": 2, **overrides})

    @property
    def factor(self) -> int:
        """Frames per finest-scale token (4 in the paper)."""
        return 2**self.down_stages

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["body_levels"] = list(self.body_levels)
        d["hand_levels"] = list(self.hand_levels)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TokenizerConfig:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise CheckpointError(f"unknown tokenizer config keys {unknown}")
        return cls(**d)
