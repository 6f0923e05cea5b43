"""Tiny generator configurations and random token pyramids for the model tests."""

from __future__ import annotations

import torch

from robostar_generator.model import (
    BackboneConfig,
    GeneratorConfig,
    NextScaleGenerator,
    build_backbone,
    scale_lengths,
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
    torch.manual_seed(seed)
    cfg = tiny_config(**overrides)
    return NextScaleGenerator(cfg, build_backbone(cfg.backbone))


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
        for L in scale_lengths(lengths, cfg.divisors)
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
