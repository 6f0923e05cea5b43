"""Tiny generator configurations and random token pyramids for the model tests."""

from __future__ import annotations

import torch

from robostar_generator.model import (
    BackboneConfig,
    GeneratorConfig,
    NextScaleGenerator,
    Objective,
    batch_scale_lengths,
    build_backbone,
)
from robostar_generator.model.config import PARTS


def tiny_config(**overrides) -> GeneratorConfig:
    """A 2-layer, 32-wide generator on the from-scratch byte encoder (1 layer)."""
    kw = dict(
        d_model=32,
        n_layers=2,
        n_heads=2,
        d_ff=64,
        dropout=0.0,
        max_tokens=24,
        backbone=BackboneConfig(
            kind="scratch", scratch_width=32, scratch_layers=1, scratch_heads=2, max_length=512
        ),
    )
    kw.update(overrides)
    return GeneratorConfig(**kw)


def tiny_network(seed: int = 0, **overrides) -> NextScaleGenerator:
    """A tiny network; ``overrides`` may name architecture and objective fields alike."""
    torch.manual_seed(seed)
    names = set(Objective.field_names())
    objective = Objective(**{k: v for k, v in overrides.items() if k in names})
    cfg = tiny_config(**{k: v for k, v in overrides.items() if k not in names})
    return NextScaleGenerator(cfg, build_backbone(cfg.backbone), objective)


def random_pyramid(
    cfg: GeneratorConfig, lengths: torch.Tensor, seed: int = 0
) -> list[dict[str, torch.Tensor]]:
    """Random ids per scale {part: (B, max L_m)} (padding holds random ids too)."""
    g = torch.Generator().manual_seed(seed)
    return [
        {
            p: torch.randint(cfg.vocab_sizes[p], (len(lengths), int(L.max())), generator=g)
            for p in PARTS
        }
        for L in batch_scale_lengths(lengths, cfg.divisors)
    ]


def tiny_tokenizer(seed: int = 0):
    """A randomly initialised, very small part-wise FSQ tokenizer (paper levels)."""
    from robostar_generator.tokenizer.config import TokenizerConfig
    from robostar_generator.tokenizer.model import MotionTokenizer

    torch.manual_seed(seed)
    return MotionTokenizer(TokenizerConfig(width=16, latent_dim=16, depth=1)).eval()


def tiny_sign_generator(seed: int = 0, retriever=None, **overrides):
    from robostar_generator.model import SignGenerator

    return SignGenerator(tiny_network(seed, **overrides), tiny_tokenizer(seed), retriever)


WORDS = ("hello", "thank", "you", "good", "morning", "friend")


def toy_motions(n: int, seed: int = 0):
    """Sentences of 1-3 words; each word contributes 12 frames of its own sinusoid pattern."""
    import numpy as np

    from robostar_core.motion import Motion

    rng = np.random.default_rng(seed)
    dims = np.arange(133)
    out = []
    for i in range(n):
        words = [WORDS[j] for j in rng.integers(0, len(WORDS), size=rng.integers(1, 4))]
        frames = []
        for w in words:
            k = WORDS.index(w) + 1
            t = np.arange(12)[:, None]
            frames.append(0.5 * np.sin(0.3 * k * t + 0.1 * k * dims[None]))
        data = np.concatenate(frames) + rng.normal(0, 0.01, (12 * len(words), 133))
        out.append(Motion(data.astype(np.float32), 24.0, text=" ".join(words), name=f"toy{i}"))
    return out
