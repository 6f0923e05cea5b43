"""Checkpoint directories of the baselines and one loader for every generator kind.

A baseline checkpoint is a directory holding ``baseline.json`` (``{"format", "kind",
"config"}``), ``weights.pt`` (the network's state dict), ``backbone/`` (the language
backbone's config and tokenizer, no weights; absent for the from-scratch encoder) and
kind-specific files (``tokenizer.pt``, ``retrieval.json``, ``normalizer.npz``).
:func:`load_generator` opens these and the next-scale :class:`SignGenerator` checkpoints
(``generator.json``) alike, so one evaluation command scores every model.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from robostar_baselines.errors import BaselineCheckpointError
from robostar_generator.model.backbone import (
    LanguageBackbone,
    build_backbone,
    write_backbone_manifest,
)
from robostar_generator.model.config import BackboneConfig

FORMAT_VERSION = 1
META_FILE = "baseline.json"


def write_meta(path: Path, kind: str, config: dict[str, Any]) -> None:
    """Create ``path`` and write its ``baseline.json``."""
    path.mkdir(parents=True, exist_ok=True)
    meta = {"format": FORMAT_VERSION, "kind": kind, "config": config}
    (path / META_FILE).write_text(json.dumps(meta, indent=1))


def read_meta(path: str | Path, kind: str | None = None) -> dict[str, Any]:
    """Read ``baseline.json``; :class:`BaselineCheckpointError` if absent or of another kind."""
    path = Path(path)
    meta_file = path / META_FILE
    if not meta_file.is_file():
        raise BaselineCheckpointError(f"{path} is not a baseline checkpoint (no {META_FILE})")
    try:
        meta = json.loads(meta_file.read_text())
    except json.JSONDecodeError as exc:
        raise BaselineCheckpointError(f"{meta_file} is not valid JSON: {exc}") from None
    if meta.get("format") != FORMAT_VERSION:
        raise BaselineCheckpointError(f"{path}: format {meta.get('format')} != {FORMAT_VERSION}")
    if kind is not None and meta.get("kind") != kind:
        raise BaselineCheckpointError(f"{path} holds a {meta.get('kind')!r} model, not {kind!r}")
    return meta


def save_network(path: Path, network: torch.nn.Module, backbone: LanguageBackbone) -> None:
    """Weights plus the backbone's rebuild assets (none for the from-scratch encoder)."""
    torch.save(network.state_dict(), path / "weights.pt")
    if backbone.kind != "scratch":
        write_backbone_manifest(backbone, path / "backbone")


def load_backbone(path: Path, cfg: BackboneConfig) -> LanguageBackbone:
    """Rebuild a saved backbone's architecture (weights come from ``weights.pt``)."""
    assets = None if cfg.kind == "scratch" else path / "backbone"
    return build_backbone(cfg, assets=assets)


def load_weights(path: Path, network: torch.nn.Module) -> None:
    """Load ``weights.pt`` into ``network`` (strict)."""
    try:
        state = torch.load(path / "weights.pt", map_location="cpu", weights_only=True)
        network.load_state_dict(state)
    except (OSError, RuntimeError) as exc:
        raise BaselineCheckpointError(f"cannot load {path / 'weights.pt'}: {exc}") from None


def checkpoint_kind(path: str | Path) -> str:
    """``"next_scale"`` (a :class:`SignGenerator` directory), ``"soke"`` or ``"progressive"``."""
    path = Path(path)
    if (path / "generator.json").is_file():
        return "next_scale"
    return str(read_meta(path)["kind"])


def load_generator(path: str | Path, device: str | torch.device = "cpu"):
    """Load any generator checkpoint; every kind has ``generate(texts, lengths=None)``.

    Returns a :class:`~robostar_generator.model.SignGenerator`,
    :class:`~robostar_baselines.soke.SOKEGenerator` or
    :class:`~robostar_baselines.progressive.ProgressiveTransformer`.
    """
    kind = checkpoint_kind(path)
    if kind == "next_scale":
        from robostar_generator.model import SignGenerator

        return SignGenerator.load(path, device=device)
    if kind == "soke":
        from robostar_baselines.soke import SOKEGenerator

        return SOKEGenerator.load(path, device=device)
    if kind == "progressive":
        from robostar_baselines.progressive import ProgressiveTransformer

        return ProgressiveTransformer.load(path, device=device)
    raise BaselineCheckpointError(f"{path} holds an unknown model kind {kind!r}")
