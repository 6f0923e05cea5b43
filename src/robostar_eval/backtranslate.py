"""The frozen Hybrid FSQ-T5 back-translator (paper A.5) as the evaluation uses it.

A checkpoint directory, as
:func:`robostar_training.backtranslator.train_backtranslator` writes it::

    DIR/backtranslator.pt     config, weights, validation history
    DIR/motion_tokenizer.pt   a copy of the frozen motion tokenizer
    DIR/text_tokenizer/       the text tokenizer (save_pretrained)

Generated motions are linearly resampled to their reference length before back-translation.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from robostar_eval.backtranslator import BackTranslatorConfig, HybridFSQT5
from robostar_eval.bleu import corpus_bleu, resample_to_length
from robostar_eval.bt_features import MotionFeatures, extract_features
from robostar_eval.exceptions import CheckpointError, InvalidInputError, MismatchError
from robostar_generator.tokenizer.model import MotionTokenizer

__all__ = ["CHECKPOINT_FORMAT", "BackTranslator", "collate_features"]

CHECKPOINT_FORMAT = "robostar-backtranslator-v1"


class BackTranslator:
    """A (frozen) back-translator: motion tokenizer + Hybrid FSQ-T5 + text tokenizer.

    Args:
        model: the network; tokenizer: the frozen motion tokenizer; text_tokenizer: a
            transformers tokenizer matching the model's vocabulary.
    """

    def __init__(self, model: HybridFSQT5, tokenizer: MotionTokenizer, text_tokenizer) -> None:
        self.model = model
        self.tokenizer = tokenizer
        self.text_tokenizer = text_tokenizer
        self.device = next(model.parameters()).device
        self.extra: dict = {}  # training history of a loaded checkpoint
        self.sha256: str | None = None  # of the loaded backtranslator.pt

    # --- inference ----------------------------------------------------------------------------
    def _batch(self, feats: Sequence[MotionFeatures]) -> tuple[dict, torch.Tensor, torch.Tensor]:
        return collate_features(feats, self.device)

    @torch.no_grad()
    def translate_features(
        self, feats: Sequence[MotionFeatures], *, batch_size: int = 64, progress: bool = False
    ) -> list[str]:
        """Texts for precomputed features."""
        self.model.eval()
        out: list[str] = []
        starts = range(0, len(feats), batch_size)
        for s in tqdm(starts, desc="back-translate", disable=not progress):
            codes, stats, mask = self._batch(feats[s : s + batch_size])
            ids = self.model.generate(codes, stats, mask)
            out += [
                t.strip() for t in self.text_tokenizer.batch_decode(ids, skip_special_tokens=True)
            ]
        return out

    def translate(
        self,
        motions: Sequence[np.ndarray],
        *,
        lengths: Sequence[int] | None = None,
        batch_size: int = 64,
        progress: bool = False,
    ) -> list[str]:
        """Back-translate raw motions (T_i, 133) [rad] at the tokenizer's frame rate.

        Args:
            lengths: optional reference lengths; each motion is first linearly resampled to
                its reference length (generated motions, paper A.5).
        """
        if lengths is not None:
            if len(lengths) != len(motions):
                raise MismatchError(f"{len(motions)} motions but {len(lengths)} lengths")
            motions = [resample_to_length(m, int(n)) for m, n in zip(motions, lengths, strict=True)]
        feats = extract_features(self.tokenizer, motions)
        return self.translate_features(feats, batch_size=batch_size, progress=progress)

    def bleu(
        self,
        motions: Sequence[np.ndarray],
        references: Sequence[str],
        *,
        lengths: Sequence[int] | None = None,
        progress: bool = False,
    ) -> tuple[dict[str, float], list[str]]:
        """Corpus BLEU-1..4 of the back-translations against ``references``; and the texts."""
        hyps = self.translate(motions, lengths=lengths, progress=progress)
        return corpus_bleu(hyps, references), hyps

    # --- persistence --------------------------------------------------------------------------
    def save(self, directory: str | Path, *, extra: dict | None = None) -> None:
        """Write the three parts into ``directory`` (see the module docstring)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        self.tokenizer.save(d / "motion_tokenizer.pt")
        self.text_tokenizer.save_pretrained(str(d / "text_tokenizer"))
        payload = {
            "format": CHECKPOINT_FORMAT,
            "config": self.model.config.to_dict(),
            "t5_config": self.model.t5.config.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in self.model.state_dict().items()},
            "extra": dict(extra or {}),
        }
        tmp = d / "backtranslator.pt.tmp"
        torch.save(payload, tmp)
        tmp.replace(d / "backtranslator.pt")

    @classmethod
    def load(cls, directory: str | Path, *, device: str = "cpu") -> BackTranslator:
        """Read a directory written by :meth:`save`; the model is frozen (eval, no grad)."""
        from transformers import AutoTokenizer, T5Config

        d = Path(directory)
        path = d / "backtranslator.pt"
        if not path.is_file():
            raise CheckpointError(f"no back-translator checkpoint at {path}")
        try:
            payload = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises many types for corrupt files
            raise CheckpointError(f"cannot read {path}: {exc}") from None
        if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(f"{path} is not a {CHECKPOINT_FORMAT} checkpoint")
        config = BackTranslatorConfig.from_dict(payload["config"])
        config.pretrained = None  # the architecture comes from the saved T5 config
        text_tok = AutoTokenizer.from_pretrained(str(d / "text_tokenizer"))
        t5c = T5Config.from_dict(payload["t5_config"])
        model = HybridFSQT5.from_t5_config(config, t5c)
        try:
            model.load_state_dict(payload["state_dict"])
        except RuntimeError as exc:
            raise CheckpointError(f"{path}: weights do not fit the config: {exc}") from None
        model.to(device).eval().requires_grad_(False)
        tokenizer = MotionTokenizer.load(d / "motion_tokenizer.pt", device=device)
        tokenizer.requires_grad_(False)
        bt = cls(model, tokenizer, text_tok)
        bt.extra = payload.get("extra", {})
        bt.sha256 = hashlib.sha256(path.read_bytes()).hexdigest()
        return bt


def collate_features(
    feats: Sequence[MotionFeatures], device: torch.device | str = "cpu"
) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
    """Pad features to a batch: codes {part: (B, L)}, stats (B, L, 399), mask (B, L) bool."""
    if len(feats) == 0:
        raise InvalidInputError("empty batch")
    L = max(f.length for f in feats)
    B = len(feats)
    parts = list(feats[0].codes)
    codes = {p: torch.zeros(B, L, dtype=torch.long) for p in parts}
    stats = torch.zeros(B, L, feats[0].stats.shape[1])
    mask = torch.zeros(B, L, dtype=torch.bool)
    for b, f in enumerate(feats):
        n = f.length
        for p in parts:
            codes[p][b, :n] = torch.from_numpy(f.codes[p])
        stats[b, :n] = torch.from_numpy(f.stats)
        mask[b, :n] = True
    return {p: c.to(device) for p, c in codes.items()}, stats.to(device), mask.to(device)
