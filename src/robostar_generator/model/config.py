"""Configuration of the next-scale generator (paper sec. 3.2, appendix A.1-A.3).

Every number defaults to the paper's value; the embedded default shrinks only the sizes
(model width, depth) so it trains on a CPU.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, field
from typing import Any

from robostar_core.motion import layout
from robostar_generator.model.exceptions import GeneratorConfigError

PARTS: tuple[str, ...] = ("body", "left_hand", "right_hand")
PAPER_DIVISORS: tuple[int, ...] = (8, 4, 2, 1)


@dataclass
class BackboneConfig:
    """Which language backbone encodes the prompt (and, for HF families, decodes motion).

    Attributes:
        kind: ``"minilm"`` (the embedded pretrained all-MiniLM-L6-v2 encoder + our decoder),
            ``"scratch"`` (a randomly initialised byte-level transformer encoder + our decoder)
            or ``"hf"`` (an mT5 / T5 / Flan-T5 / mBART encoder-decoder from ``path``; its own
            decoder stack reads the motion-token embeddings).
        path: local checkpoint directory for ``"hf"`` (and optionally ``"minilm"``; default
            is the wheel's folder).
        max_length: prompt length limit [backbone tokens]; longer prompts are truncated with
            a warning. ``None``: 256 for ``"minilm"`` (word pieces), 512 for ``"scratch"``
            (bytes: three serialised prototypes alone take about 300) and ``"hf"``.
        pretrained: load the checkpoint weights (``False`` builds the architecture only; a
            saved generator restores its own weights).
        scratch_width, scratch_layers, scratch_heads: the from-scratch encoder's size.
        frozen: keep the pretrained encoder fixed (``"minilm"`` only): it is not trained,
            runs in eval mode without gradients, is left out of saved checkpoints and is
            reloaded from ``path`` / the wheel (whose version the checkpoint records and
            checks). The embedded default uses this: the weights stay in their wheel.
    """

    kind: str = "minilm"
    path: str | None = None
    max_length: int | None = None
    pretrained: bool = True
    scratch_width: int = 256
    scratch_layers: int = 4
    scratch_heads: int = 4
    frozen: bool = False

    @property
    def length_limit(self) -> int:
        """``max_length`` or the kind's default."""
        if self.max_length is not None:
            return int(self.max_length)
        return 256 if self.kind == "minilm" else 512


@dataclass
class GeneratorConfig:
    """The generator network: its architecture only (the loss weights and schedules it is
    trained with are :class:`~robostar_generator.model.objective.Objective`).

    Attributes:
        divisors: temporal divisors, coarse to fine, the last one 1 (paper: (8, 4, 2, 1);
            (1,) is the single-scale ablation).
        vocab_sizes: FSQ codebook size per part (body 96, hands 192).
        d_model: decoder width D (for ``backbone.kind == "hf"`` the backbone's d_model wins).
        n_layers, n_heads, d_ff, dropout: our decoder's size (ignored for HF decoders).
        max_tokens: largest finest-scale length L_M; the length classifier has this many
            classes (paper: 100).
        retrieval: serialise retrieved dictionary prototypes into the prompt (Table A).
        retrieval_top_k, retrieval_tokens: K = 3 prototypes, 10 tokens per part each (K > 3 is
            an extension: every matched word of a longer sentence gets its cue; 0 tokens keeps
            each prototype's own length, an extension of the cue memory).
        retrieval_memory: the cues enter the decoder's cross-attention memory as motion-token
            embeddings instead of being serialised into the text prompt (an extension, see
            :mod:`robostar_generator.model.cue_memory`).
        relative_time: add a relative-time embedding to every decoder input (its place in its
            scale) and cue token (its place in the concatenated cues): an extension, see
            :class:`robostar_generator.model.cue_memory.RelativeTime`.
        fps: frame rate of decoded motion [frames/s].
        backbone: see :class:`BackboneConfig`.
    """

    divisors: tuple[int, ...] = PAPER_DIVISORS
    vocab_sizes: dict[str, int] = field(default_factory=layout.codebook_sizes)
    d_model: int = 256
    n_layers: int = 4
    n_heads: int = 4
    d_ff: int = 1024
    dropout: float = 0.1
    max_tokens: int = 100
    retrieval: bool = True
    retrieval_top_k: int = 3
    retrieval_tokens: int = 10
    retrieval_memory: bool = False
    relative_time: bool = False
    fps: float = layout.DEFAULT_FPS
    backbone: BackboneConfig = field(default_factory=BackboneConfig)

    def __post_init__(self) -> None:
        if isinstance(self.backbone, dict):
            self.backbone = BackboneConfig(**self.backbone)
        self.divisors = tuple(int(d) for d in self.divisors)
        self.validate()

    @property
    def num_scales(self) -> int:
        """M, the number of temporal scales."""
        return len(self.divisors)

    def validate(self) -> None:
        """Raise :class:`GeneratorConfigError` naming the first inconsistent value."""
        d = self.divisors
        if not d or any(x < 1 for x in d):
            raise GeneratorConfigError(f"divisors must be positive integers, got {d}")
        if d[-1] != 1:
            raise GeneratorConfigError(f"the finest divisor must be 1, got divisors {d}")
        if any(a <= b for a, b in itertools.pairwise(d)):
            raise GeneratorConfigError(f"divisors must be strictly decreasing, got {d}")
        if sorted(self.vocab_sizes) != sorted(PARTS) or min(self.vocab_sizes.values()) < 2:
            raise GeneratorConfigError(f"vocab_sizes must give >= 2 codes for {PARTS}")
        if self.d_model % self.n_heads:
            raise GeneratorConfigError(f"d_model={self.d_model} not divisible by {self.n_heads}")
        if not 1 <= self.max_tokens <= 10000:
            raise GeneratorConfigError(f"max_tokens={self.max_tokens} outside [1, 10000]")
        if self.retrieval_top_k < 1 or self.retrieval_tokens < 0:
            raise GeneratorConfigError(
                f"retrieval_top_k={self.retrieval_top_k} must be >= 1 and retrieval_tokens="
                f"{self.retrieval_tokens} >= 0 (0 = each prototype's own length)"
            )
        if not 0.0 <= self.dropout <= 1.0:
            raise GeneratorConfigError(f"dropout={self.dropout} outside [0, 1]")
        if self.backbone.kind not in ("minilm", "scratch", "hf"):
            raise GeneratorConfigError(
                f"backbone.kind={self.backbone.kind!r}; expected 'minilm', 'scratch' or 'hf'"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict (round trip: ``GeneratorConfig(**cfg.to_dict())``)."""
        out = asdict(self)
        out["divisors"] = list(self.divisors)
        return out
