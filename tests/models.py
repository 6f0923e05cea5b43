"""Small real models for tests (untrained, built from configs: no download, seconds)."""

from __future__ import annotations

from pathlib import Path


def tiny_generator_checkpoint(path: Path) -> Path:
    """Save a small untrained SignGenerator (+ its tokenizer) checkpoint at ``path``."""
    import torch

    from robostar_generator.model import SignGenerator
    from robostar_generator.model.config import BackboneConfig, GeneratorConfig
    from robostar_generator.tokenizer import MotionTokenizer, TokenizerConfig

    torch.manual_seed(0)
    tok = MotionTokenizer(TokenizerConfig(width=32, latent_dim=32, depth=1))
    cfg = GeneratorConfig(
        d_model=64,
        n_layers=2,
        n_heads=2,
        d_ff=128,
        max_tokens=16,
        retrieval=False,
        backbone=BackboneConfig(
            kind="scratch", scratch_width=64, scratch_layers=1, scratch_heads=2
        ),
    )
    SignGenerator.build(cfg, tok).save(path)
    return path


def tiny_generator_with_dictionary(path: Path, words: tuple[str, ...]) -> Path:
    """The tiny checkpoint of :func:`tiny_generator_checkpoint` with a sign dictionary of
    ``words`` (``retrieval.json``; the prompts stay cue-free, ``retrieval=False``)."""
    import numpy as np

    from robostar_generator.model import SignGenerator
    from robostar_generator.model.retrieval import SignRetriever

    gen = SignGenerator.load(tiny_generator_checkpoint(path.with_name(path.name + "-plain")))
    codes = {p: np.arange(10) for p in ("body", "left_hand", "right_hand")}
    gen.retriever = SignRetriever({w: codes for w in words})
    gen.save(path)
    return path
