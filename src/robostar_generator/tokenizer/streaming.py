"""Streaming decode: finest-scale token prefixes in, *final* motion frames out.

The decoder is a stack of symmetric (non-causal) convolutions, so output frame ``f`` depends on
tokens ``lo(f) .. hi(f)`` (:meth:`Decoder.token_reach`); with the default config (depth 3, dilation
growth 3, two stages; the paper's too, width does not matter) ``hi(f) = f // 4 + 21`` for the
first frame of a token and ``f // 4 + 22`` for the other three, i.e. a lookahead of 22 tokens
(88 frames, 3.7 s at 24 fps). A frame is *final* once every token
it depends on has arrived: with ``n`` tokens received, frames ``f`` with ``hi(f) <= n - 1`` are
final and equal the batch decode of the complete sequence exactly (the conv's zero padding is
only ever seen at the left sequence start, as in the batch decode). :meth:`finish` declares the
sequence complete and returns the remaining frames, which then see the same right-end padding as
the batch decode. The latency of the stream is therefore ``lookahead + 1`` tokens before the first
frames, then 4 frames per token.

Each push re-decodes only a window starting at ``lo`` of the first pending frame (the decoder is
shift-equivariant by 4 frames per token away from the sequence start), so the cost per push is
bounded by the receptive field, not by the prefix length.

A decoder with a hold gate (:mod:`.hold_gate`) ends in a causal recurrence over frames: the
window gives the proposals and gates of the pending frames, and the recurrence continues from
the last frame emitted, so the stream still equals the batch decode.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch

from robostar_core.motion import layout

from .exceptions import ShapeError, TokenIndexError
from .hold_gate import apply_hold
from .model import MotionTokenizer

__all__ = ["StreamingDecoder"]


class StreamingDecoder:
    """Incremental decoder over one sequence of finest-scale tokens.

    Args:
        tokenizer: a trained :class:`MotionTokenizer` (put in eval mode).

    Use :meth:`push` with new tokens ``{part: (n_new,)}`` (every part the same count) and get
    the newly final raw frames (F, 133); :meth:`finish` returns the rest.
    """

    def __init__(self, tokenizer: MotionTokenizer) -> None:
        # eval() walks every submodule: only when needed (a decoder is made per sentence)
        self.tokenizer = tokenizer.eval() if tokenizer.training else tokenizer
        self._decoder = tokenizer.parts["body"].decoder  # all parts share the architecture
        self._tokens: dict[str, list[int]] = {p: [] for p in layout.PARTS}
        self._emitted = 0  # frames returned so far
        self._last: torch.Tensor | None = None  # (1, 133) the last frame returned (hold gate)
        self._part_index = {p: tokenizer._index(p) for p in layout.PARTS}
        self._finished = False

    @property
    def num_tokens(self) -> int:
        return len(self._tokens["body"])

    @property
    def frames_emitted(self) -> int:
        return self._emitted

    @property
    def lookahead(self) -> int:
        """Most tokens past a frame's own token (``f // 4``) that the frame depends on."""
        f = self.tokenizer.factor
        return max(self._decoder.token_reach(r)[1] for r in range(f))

    def final_frames(self, n_tokens: int) -> int:
        """Number of leading frames that are final once ``n_tokens`` tokens have arrived.

        The largest ``F`` with ``hi(F - 1) <= n_tokens - 1`` (``hi`` is non-decreasing).
        """
        lo, hi = 0, n_tokens * self.tokenizer.factor  # answer in [lo, hi]
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if self._decoder.token_reach(mid - 1)[1] <= n_tokens - 1:
                lo = mid
            else:
                hi = mid - 1
        return lo

    def push(self, tokens: Mapping[str, torch.Tensor | np.ndarray | list[int]]) -> np.ndarray:
        """Append tokens and return the frames that became final, raw (F, 133) float32."""
        if self._finished:
            raise ShapeError("StreamingDecoder.push after finish(); start a new decoder")
        new = {
            p: np.asarray(tokens[p], dtype=np.int64).reshape(-1)
            for p in layout.PARTS
            if p in tokens
        }
        counts = {p: v.shape[0] for p, v in new.items()}
        if len(new) != len(layout.PARTS) or len(set(counts.values())) != 1:
            raise ShapeError(f"push needs the same number of tokens for every part, got {counts}")
        for p, K in self.tokenizer.vocab_sizes.items():  # validate before mutating the buffer
            bad = new[p][(new[p] < 0) | (new[p] >= K)]
            if bad.size:
                raise TokenIndexError(f"{p} token id {int(bad[0])} outside the vocabulary [0, {K})")
        for p in layout.PARTS:
            self._tokens[p].extend(int(i) for i in new[p])
        return self._emit(self.final_frames(self.num_tokens))

    def finish(self) -> np.ndarray:
        """Declare the sequence complete; return all remaining frames (F, 133)."""
        self._finished = True
        if self.num_tokens == 0:
            return np.zeros((0, layout.DIM), dtype=np.float32)
        return self._emit(self.num_tokens * self.tokenizer.factor)

    def _emit(self, upto: int) -> np.ndarray:
        if upto <= self._emitted:
            return np.zeros((0, layout.DIM), dtype=np.float32)
        f = self.tokenizer.factor
        # first token any pending frame depends on: decoding from there is exact for them
        start = max(0, self._decoder.token_reach(self._emitted)[0])
        window = {
            p: torch.tensor(self._tokens[p][start:], dtype=torch.long)[None] for p in layout.PARTS
        }
        lo, hi = self._emitted - start * f, upto - start * f
        self._emitted = upto
        if not self.tokenizer.hold_gated:
            raw = self.tokenizer.decode(window)[0]  # (4 (n - start), 133)
            return raw[lo:hi].cpu().numpy().astype(np.float32)
        proposal, gates = self.tokenizer.decode_proposals(window)  # (1, 4 (n - start), 133)
        out = proposal[:, lo:hi].clone()
        for p, ix in self._part_index.items():
            previous = None if self._last is None else self._last[:, ix]
            out[..., ix] = apply_hold(proposal[:, lo:hi, ix], gates[p][:, lo:hi], previous)
        self._last = out[:, -1]
        return out[0].cpu().numpy().astype(np.float32)
