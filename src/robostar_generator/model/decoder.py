"""Motion decoders: causal self-attention over the current scale, cross-attention to text.

Both implementations share one call, ``decoder(x, memory, memory_mask, cache=None,
use_cache=False) -> (h, cache)``:

- x: (B, L, D) decoder inputs (motion-token embeddings + scale + position + H_m);
- memory: (B, S, H) encoder states, memory_mask: (B, S) bool (True = real token);
- cache: the state returned by the previous call *within the same scale* (a scale starts
  with ``cache=None`` or with ``decoder.new_cache(memory)``: self-attention never sees another
  scale).

``decoder.new_cache(memory)`` returns an empty per-scale cache (or ``None``). Ours fills in the
cross-attention keys/values of the memory, computed once per sentence by ``memory_kv`` and
shared by every scale: the memory is the same for all of them, and projecting it (text states
plus cue rows, about 90 rows of width 384) is the most expensive part of a decoding step.

:class:`TransformerMotionDecoder` is ours (pre-LN, used with the MiniLM / from-scratch
encoders); :class:`HFMotionDecoder` runs a Hugging Face encoder-decoder's own decoder stack
(mT5 / T5 / Flan-T5 / mBART) on ``inputs_embeds``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import nn


@dataclass
class LayerCache:
    """Keys/values of one layer: self-attention grows by one step per call; cross is fixed."""

    self_k: torch.Tensor | None = None  # (B, h, t, dh)
    self_v: torch.Tensor | None = None
    cross_k: torch.Tensor | None = None  # (B, h, S, dh)
    cross_v: torch.Tensor | None = None


MemoryKV = list[tuple[torch.Tensor, torch.Tensor]]  # per layer: cross keys, values (B, h, S, dh)


@dataclass
class DecoderCache:
    """KV cache of :class:`TransformerMotionDecoder` for one scale."""

    layers: list[LayerCache] = field(default_factory=list)

    @classmethod
    def from_memory(cls, memory_kv: MemoryKV) -> DecoderCache:
        """An empty cache whose cross-attention keys/values are ``memory_kv`` (shared, never
        written in place)."""
        return cls([LayerCache(cross_k=k, cross_v=v) for k, v in memory_kv])

    @property
    def length(self) -> int:
        """Number of positions already cached."""
        if not self.layers or self.layers[0].self_k is None:
            return 0
        return self.layers[0].self_k.shape[2]


class _Attention(nn.Module):
    def __init__(self, d_model: int, n_heads: int, kv_dim: int, dropout: float) -> None:
        super().__init__()
        self.h = n_heads
        self.q = nn.Linear(d_model, d_model)
        self.kv = nn.Linear(kv_dim, 2 * d_model)
        self.o = nn.Linear(d_model, d_model)
        self.dropout = dropout

    def split(self, x: torch.Tensor) -> torch.Tensor:  # (B, L, D) -> (B, h, L, dh)
        B, L, D = x.shape
        return x.view(B, L, self.h, D // self.h).transpose(1, 2)

    def project_kv(self, src: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        k, v = self.kv(src).chunk(2, dim=-1)
        return self.split(k), self.split(v)

    def attend(
        self, x: torch.Tensor, k: torch.Tensor, v: torch.Tensor, mask: torch.Tensor | None, causal
    ) -> torch.Tensor:
        q = self.split(self.q(x))
        p = self.dropout if self.training else 0.0
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=mask, dropout_p=p, is_causal=causal)
        B, _, L, _ = y.shape
        return self.o(y.transpose(1, 2).reshape(B, L, -1))


class _DecoderLayer(nn.Module):
    def __init__(self, d_model: int, n_heads: int, d_ff: int, mem_dim: int, dropout: float):
        super().__init__()
        self.ln_self = nn.LayerNorm(d_model)
        self.self_attn = _Attention(d_model, n_heads, d_model, dropout)
        self.ln_cross = nn.LayerNorm(d_model)
        self.cross_attn = _Attention(d_model, n_heads, mem_dim, dropout)
        self.ln_ff = nn.LayerNorm(d_model)
        self.ff = nn.Sequential(
            nn.Linear(d_model, d_ff), nn.GELU(), nn.Dropout(dropout), nn.Linear(d_ff, d_model)
        )
        self.drop = nn.Dropout(dropout)

    def forward(self, x, memory, mem_mask, cache: LayerCache | None):
        h = self.ln_self(x)
        k, v = self.self_attn.project_kv(h)
        if cache is not None and cache.self_k is not None:
            k = torch.cat([cache.self_k, k], dim=2)
            v = torch.cat([cache.self_v, v], dim=2)
        L = x.shape[1]
        past = k.shape[2] - L
        if past == 0:
            x = x + self.drop(self.self_attn.attend(h, k, v, None, causal=L > 1))
        elif L == 1:  # one new query (a cached decoding step) sees every key: no mask
            x = x + self.drop(self.self_attn.attend(h, k, v, None, causal=False))
        else:  # new queries at positions past..past+L-1 see keys 0..their own position
            allowed = torch.ones(L, k.shape[2], dtype=torch.bool, device=x.device).tril(past)
            x = x + self.drop(self.self_attn.attend(h, k, v, allowed, causal=False))
        if cache is not None:
            cache.self_k, cache.self_v = k, v
            if cache.cross_k is None:
                cache.cross_k, cache.cross_v = self.cross_attn.project_kv(memory)
            ck, cv = cache.cross_k, cache.cross_v
        else:
            ck, cv = self.cross_attn.project_kv(memory)
        x = x + self.drop(self.cross_attn.attend(self.ln_cross(x), ck, cv, mem_mask, causal=False))
        return x + self.drop(self.ff(self.ln_ff(x)))


class TransformerMotionDecoder(nn.Module):
    """Pre-LN transformer decoder with a per-scale KV cache.

    Args:
        d_model: width D; n_heads, d_ff, n_layers: size; memory_dim: encoder width H.
    """

    def __init__(
        self,
        *,
        d_model: int,
        n_heads: int,
        d_ff: int,
        n_layers: int,
        memory_dim: int,
        dropout: float = 0.1,
    ) -> None:
        super().__init__()
        self.d_model = d_model
        self.layers = nn.ModuleList(
            _DecoderLayer(d_model, n_heads, d_ff, memory_dim, dropout) for _ in range(n_layers)
        )
        self.ln_out = nn.LayerNorm(d_model)
        self.drop = nn.Dropout(dropout)

    def memory_kv(self, memory: torch.Tensor, mask: torch.Tensor | None = None) -> MemoryKV:
        """Cross-attention keys/values of the memory (B, S, H), one pair per layer.

        With ``mask`` (B, S) only the real rows are projected; the keys/values of padded rows
        are zeros, which attention never reads (their mask is False). A guided batch pads the
        two-row empty prompt to the sentence's memory length, so this halves the work.
        """
        if mask is None or bool(mask.all()):
            return [layer.cross_attn.project_kv(memory) for layer in self.layers]
        rows = memory[mask][None]  # (1, N, H) the real rows of every sample
        out = []
        for layer in self.layers:
            k, v = layer.cross_attn.project_kv(rows)  # (1, h, N, dh)
            full_k = k.new_zeros(*mask.shape, k.shape[1], k.shape[3])  # (B, S, h, dh)
            full_v = torch.zeros_like(full_k)
            full_k[mask], full_v[mask] = k[0].transpose(0, 1), v[0].transpose(0, 1)
            out.append((full_k.transpose(1, 2), full_v.transpose(1, 2)))
        return out

    def new_cache(self, memory: torch.Tensor, memory_kv: MemoryKV | None = None) -> DecoderCache:
        """An empty cache for one scale, its cross-attention keys/values those of ``memory``
        (``memory_kv`` when given, computed once and shared by every scale of a sentence)."""
        return DecoderCache.from_memory(self.memory_kv(memory) if memory_kv is None else memory_kv)

    def forward(
        self,
        x: torch.Tensor,
        memory: torch.Tensor,
        memory_mask: torch.Tensor,
        cache: DecoderCache | None = None,
        use_cache: bool = False,
    ) -> tuple[torch.Tensor, DecoderCache | None]:
        """(B, L, D) inputs -> (B, L, D) hidden states and the updated cache."""
        if use_cache and cache is None:
            cache = DecoderCache([LayerCache() for _ in self.layers])
        mask = memory_mask[:, None, None, :]  # (B, 1, 1, S) True = attend
        x = self.drop(x)
        for i, layer in enumerate(self.layers):
            x = layer(x, memory, mask, cache.layers[i] if cache is not None else None)
        return self.ln_out(x), cache


class HFMotionDecoder(nn.Module):
    """A Hugging Face encoder-decoder's decoder stack reading motion embeddings.

    Args:
        decoder: ``model.get_decoder()`` of a T5Model / MT5Model / MBartModel (anything whose
            forward takes ``inputs_embeds``, ``encoder_hidden_states``,
            ``encoder_attention_mask``, ``cache`` and ``use_cache``).
        d_model: its hidden size.
    """

    def __init__(self, decoder: nn.Module, d_model: int) -> None:
        super().__init__()
        self.stack = decoder
        self.d_model = d_model

    def memory_kv(self, memory: torch.Tensor, mask: torch.Tensor | None = None) -> None:
        """Nothing to share: the Hugging Face stack builds its own cache."""
        return None

    def new_cache(self, memory: torch.Tensor, memory_kv: None = None) -> None:
        """``None``: the stack's own cache starts empty on the first call of a scale."""
        return None

    def forward(self, x, memory, memory_mask, cache=None, use_cache: bool = False):
        """Same contract as :meth:`TransformerMotionDecoder.forward`."""
        out = self.stack(
            inputs_embeds=x,
            encoder_hidden_states=memory,
            encoder_attention_mask=memory_mask.long(),
            cache=cache,
            use_cache=use_cache,
            return_dict=True,
        )
        return out.last_hidden_state, (out.cache if use_cache else None)
