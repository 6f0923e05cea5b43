"""Hybrid FSQ-T5 back-translator (paper appendix A.5): motion -> text, used as a frozen judge.

Encoder input per 4-frame token position (reads top to bottom like the architecture):

1. frozen part FSQ codes (body, left hand, right hand) -> one learned embedding per part,
   concatenated and projected to d_model: ``h_code``;
2. continuous chunk statistics (mean, endpoint displacement, std; 399-D) -> LayerNorm +
   linear: ``h_cont``;
3. gated fusion ``g = sigmoid(W [h_code; h_cont])``, ``h = g * h_code + (1 - g) * h_cont``;
4. a T5-family encoder-decoder on ``inputs_embeds = h`` produces the sentence.

Training losses (all on the encoder output ``e``): seq2seq cross-entropy, plus
``w_ctc`` x content-word CTC (a linear head over the content vocabulary, blank = 0),
``w_sem`` x (1 - cos) between a projection of the masked mean of ``e`` and the frozen
sentence embedding of the reference text (semantic distillation), and ``w_mfsq`` x masked-FSQ
cross-entropy: a fraction of code positions per part is replaced by a [MASK] id and the
original codes are predicted from ``e``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from robostar_core.motion import layout
from robostar_eval.bt_features import STATS_DIM
from robostar_eval.exceptions import CheckpointError

__all__ = ["BackTranslatorConfig", "HybridFSQT5"]


@dataclass
class BackTranslatorConfig:
    """Architecture and loss weights. Defaults: a small T5 trainable on CPU."""

    vocab_sizes: dict[str, int] = field(
        default_factory=layout.codebook_sizes
    )  # FSQ codebook size per part (from the frozen tokenizer)
    content_vocab: list[str] = field(default_factory=list)  # CTC classes (blank is extra)
    text_tokenizer: str = "words"  # "words" | "bytes" | a local tokenizer directory
    pretrained: str | None = None  # local T5-family checkpoint dir (e.g. Flan-T5-base)
    d_model: int = 256  # used when not pretrained
    d_ff: int = 512
    d_kv: int = 32
    num_heads: int = 8
    num_layers: int = 3  # encoder layers (decoder: the same)
    dropout: float = 0.1
    code_dim: int = 64  # per-part code embedding width before the projection
    mask_prob: float = 0.15  # fraction of code positions masked for masked-FSQ
    sem_dim: int = 384  # sentence-embedding width (all-MiniLM-L6-v2)
    w_ctc: float = 0.3
    w_sem: float = 0.3
    w_mfsq: float = 0.3
    max_new_tokens: int = 48  # generation budget (tokens of the text tokenizer)
    num_beams: int = 1

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> BackTranslatorConfig:
        unknown = sorted(set(d) - {f.name for f in fields(cls)})
        if unknown:
            raise CheckpointError(f"unknown back-translator config keys {unknown}")
        return cls(**d)


def _build_t5(config: BackTranslatorConfig, text_vocab: int, pad_id: int, eos_id: int):
    from transformers import T5Config, T5ForConditionalGeneration

    if config.pretrained:
        model = T5ForConditionalGeneration.from_pretrained(config.pretrained)
        if model.config.vocab_size < text_vocab:
            model.resize_token_embeddings(text_vocab)
        return model
    t5c = T5Config(
        vocab_size=text_vocab,
        d_model=config.d_model,
        d_ff=config.d_ff,
        d_kv=config.d_kv,
        num_heads=config.num_heads,
        num_layers=config.num_layers,
        num_decoder_layers=config.num_layers,
        dropout_rate=config.dropout,
        pad_token_id=pad_id,
        eos_token_id=eos_id,
        decoder_start_token_id=pad_id,
        feed_forward_proj="gated-gelu",
        tie_word_embeddings=True,  # scales decoder outputs by d^-0.5: sane initial logits
    )
    return T5ForConditionalGeneration(t5c)


class HybridFSQT5(nn.Module):
    """Codes + chunk statistics -> gated fusion -> T5 (see the module docstring).

    Args:
        config: architecture / loss weights.
        text_vocab: size of the text tokenizer's vocabulary.
        pad_id, eos_id: the text tokenizer's pad (= decoder start) and end ids.
    """

    def __init__(
        self,
        config: BackTranslatorConfig,
        *,
        text_vocab: int,
        pad_id: int,
        eos_id: int,
        t5: nn.Module | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        self.t5 = t5 if t5 is not None else _build_t5(config, text_vocab, pad_id, eos_id)
        d = int(self.t5.config.d_model)
        self.parts = tuple(layout.PARTS)
        # one extra id per part: [MASK] = K_p
        self.code_embed = nn.ModuleDict(
            {p: nn.Embedding(config.vocab_sizes[p] + 1, config.code_dim) for p in self.parts}
        )
        self.code_proj = nn.Linear(config.code_dim * len(self.parts), d)
        self.cont_proj = nn.Sequential(nn.LayerNorm(STATS_DIM), nn.Linear(STATS_DIM, d))
        self.gate = nn.Linear(2 * d, d)
        self.ctc_head = nn.Linear(d, len(config.content_vocab) + 1)
        self.sem_head = nn.Linear(d, config.sem_dim)
        self.mfsq_heads = nn.ModuleDict(
            {p: nn.Linear(d, config.vocab_sizes[p]) for p in self.parts}
        )

    @classmethod
    def from_t5_config(cls, config: BackTranslatorConfig, t5_config) -> HybridFSQT5:
        """An untrained model whose backbone has exactly ``t5_config`` (for loading weights)."""
        from transformers import T5ForConditionalGeneration

        t5 = T5ForConditionalGeneration(t5_config)
        return cls(
            config,
            text_vocab=t5_config.vocab_size,
            pad_id=t5_config.pad_token_id,
            eos_id=t5_config.eos_token_id,
            t5=t5,
        )

    def extra_repr(self) -> str:
        n = sum(p.numel() for p in self.parameters())
        src = self.config.pretrained or f"T5 d={self.t5.config.d_model}"
        return (
            f"backbone={src}, params={n / 1e6:.1f}M, content_vocab={len(self.config.content_vocab)}"
        )

    def fuse(self, codes: dict[str, torch.Tensor], stats: torch.Tensor) -> torch.Tensor:
        """Codes {part: (B, L)} + stats (B, L, 399) -> fused encoder inputs (B, L, d)."""
        h_code = self.code_proj(torch.cat([self.code_embed[p](codes[p]) for p in self.parts], -1))
        h_cont = self.cont_proj(stats)
        g = torch.sigmoid(self.gate(torch.cat([h_code, h_cont], dim=-1)))
        return g * h_code + (1.0 - g) * h_cont

    def mask_codes(
        self, codes: dict[str, torch.Tensor], mask: torch.Tensor, generator: torch.Generator | None
    ) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        """Replace a ``mask_prob`` fraction of valid positions per part by [MASK].

        Returns the masked codes and, per part, the (B, L) bool positions that were masked.
        """
        masked, where = {}, {}
        for p in self.parts:
            r = torch.rand(codes[p].shape, generator=generator, device=codes[p].device)
            w = (r < self.config.mask_prob) & mask
            masked[p] = torch.where(
                w, torch.full_like(codes[p], self.config.vocab_sizes[p]), codes[p]
            )
            where[p] = w
        return masked, where

    def forward(
        self,
        codes: dict[str, torch.Tensor],
        stats: torch.Tensor,
        mask: torch.Tensor,
        labels: torch.Tensor,
        *,
        ctc_targets: torch.Tensor | None = None,
        ctc_lengths: torch.Tensor | None = None,
        sentence_embedding: torch.Tensor | None = None,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """Training losses.

        Args:
            codes: {part: (B, L) long}; stats: (B, L, 399); mask: (B, L) bool valid positions.
            labels: (B, S) text ids, -100 on padding.
            ctc_targets: (B, C) content-word ids in [1, V] (0-padded); ctc_lengths: (B,).
            sentence_embedding: (B, sem_dim) frozen embedding of the reference text.

        Returns:
            ``{"loss", "ce", "ctc", "sem", "mfsq"}`` scalars (absent terms are 0).
        """
        masked, where = self.mask_codes(codes, mask, generator) if self.training else (codes, None)
        h = self.fuse(masked, stats)
        out = self.t5(inputs_embeds=h, attention_mask=mask.long(), labels=labels)
        e = out.encoder_last_hidden_state  # (B, L, d)
        zero = e.new_zeros(())
        losses = {"ce": out.loss, "ctc": zero, "sem": zero, "mfsq": zero}
        if ctc_targets is not None and ctc_lengths is not None and self.config.w_ctc > 0:
            logp = F.log_softmax(self.ctc_head(e).float(), dim=-1).transpose(0, 1)  # (L, B, V+1)
            keep = ctc_lengths > 0
            if keep.any():
                losses["ctc"] = F.ctc_loss(
                    logp[:, keep], ctc_targets[keep], mask.sum(1)[keep], ctc_lengths[keep],
                    blank=0, zero_infinity=True,
                )  # fmt: skip
        if sentence_embedding is not None and self.config.w_sem > 0:
            m = mask[..., None].to(e.dtype)
            pooled = (e * m).sum(1) / m.sum(1).clamp_min(1.0)
            cos = F.cosine_similarity(self.sem_head(pooled), sentence_embedding, dim=-1)
            losses["sem"] = (1.0 - cos).mean()
        if where is not None and self.config.w_mfsq > 0:
            terms = [
                F.cross_entropy(self.mfsq_heads[p](e[where[p]]), codes[p][where[p]])
                for p in self.parts
                if where[p].any()
            ]
            if terms:
                losses["mfsq"] = torch.stack(terms).mean()
        c = self.config
        losses["loss"] = (
            losses["ce"]
            + c.w_ctc * losses["ctc"]
            + c.w_sem * losses["sem"]
            + c.w_mfsq * losses["mfsq"]
        )
        return losses

    @torch.no_grad()
    def generate(
        self, codes: dict[str, torch.Tensor], stats: torch.Tensor, mask: torch.Tensor
    ) -> torch.Tensor:
        """Greedy (or beam) decoding -> (B, S) text ids."""
        h = self.fuse(codes, stats)
        return self.t5.generate(
            inputs_embeds=h,
            attention_mask=mask.long(),
            max_new_tokens=self.config.max_new_tokens,
            num_beams=self.config.num_beams,
            do_sample=False,
        )
