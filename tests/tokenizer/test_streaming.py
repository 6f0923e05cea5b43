from __future__ import annotations

import numpy as np
import pytest
import torch

from robostar_generator.tokenizer import ShapeError, TokenIndexError
from robostar_generator.tokenizer.config import TokenizerConfig
from robostar_generator.tokenizer.model import MotionTokenizer
from robostar_generator.tokenizer.streaming import StreamingDecoder

PARTS = ("body", "left_hand", "right_hand")


def _random_tokens(tok: MotionTokenizer, L: int, seed: int) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {p: torch.randint(0, K, (L,), generator=g) for p, K in tok.vocab_sizes.items()}


@pytest.mark.parametrize("chunk", [1, 3, 7])
def test_streaming_equals_batch_on_final_frames(
    tiny_tokenizer: MotionTokenizer, chunk: int
) -> None:
    L = 30
    toks = _random_tokens(tiny_tokenizer, L, seed=chunk)
    full = tiny_tokenizer.decode({p: t[None] for p, t in toks.items()})[0].numpy()
    stream = StreamingDecoder(tiny_tokenizer)
    got = []
    for s in range(0, L, chunk):
        out = stream.push({p: t[s : s + chunk] for p, t in toks.items()})
        got.append(out)
        n = min(s + chunk, L)
        assert stream.frames_emitted == stream.final_frames(n)
        # the emitted prefix equals the batch decode of the complete sequence
        emitted = np.concatenate(got)
        np.testing.assert_allclose(emitted, full[: len(emitted)], atol=1e-5)
    got.append(stream.finish())
    np.testing.assert_allclose(np.concatenate(got), full, atol=1e-5)


def test_final_frame_bound_is_tight(tiny_tokenizer: MotionTokenizer) -> None:
    """The first frame *not* declared final does change when more tokens arrive."""
    stream = StreamingDecoder(tiny_tokenizer)
    toks = _random_tokens(tiny_tokenizer, 24, seed=11)
    n = 16
    F = stream.final_frames(n)
    assert 0 < F < 4 * n
    prefix = tiny_tokenizer.decode({p: t[None, :n] for p, t in toks.items()})[0]
    full = tiny_tokenizer.decode({p: t[None] for p, t in toks.items()})[0]
    assert torch.allclose(prefix[:F], full[:F], rtol=0, atol=1e-7)
    assert (prefix[F] != full[F]).any()  # the next frame still sees the missing tokens


def test_lookahead_of_default_config() -> None:
    tok = MotionTokenizer(TokenizerConfig(width=8, latent_dim=8))  # depth 3, growth 3
    stream = StreamingDecoder(tok)
    # reach of the decoder in tokens: conv_in 1, stacks 1+3+9 at token and 2x resolution,
    # convs at 2x/4x; worked out in the module docstring
    assert stream.lookahead == 22
    # hi(0) = 21: frame 0 needs tokens 0..21; frames 1..4 need token 22 as well
    assert stream.final_frames(21) == 0 and stream.final_frames(22) == 1
    assert stream.final_frames(23) == 5


def test_short_stream_and_misuse(tiny_tokenizer: MotionTokenizer) -> None:
    stream = StreamingDecoder(tiny_tokenizer)
    toks = _random_tokens(tiny_tokenizer, 2, seed=0)
    assert stream.push(toks).shape == (0, 133)  # nothing final yet
    rest = stream.finish()
    full = tiny_tokenizer.decode({p: t[None] for p, t in toks.items()})[0].numpy()
    np.testing.assert_allclose(rest, full, atol=1e-5)
    with pytest.raises(ShapeError, match="after finish"):
        stream.push(toks)
    with pytest.raises(ShapeError, match="same number"):
        StreamingDecoder(tiny_tokenizer).push({"body": [1, 2], "left_hand": [1], "right_hand": [1]})
    assert StreamingDecoder(tiny_tokenizer).finish().shape == (0, 133)
    fresh = StreamingDecoder(tiny_tokenizer)
    with pytest.raises(TokenIndexError, match="right_hand token id 192"):
        fresh.push({"body": [0], "left_hand": [0], "right_hand": [192]})
    assert fresh.num_tokens == 0  # a rejected push leaves the stream unchanged


@pytest.mark.parametrize("depth", [1, 3])
def test_causal_decoder_lookahead_is_three_tokens_at_any_depth(depth: int) -> None:
    tok = MotionTokenizer(TokenizerConfig(width=8, latent_dim=8, depth=depth, causal_decoder=True))
    stream = StreamingDecoder(tok)
    # conv_in 1 token, the upsample convs 1 step at 1x and 2x, conv_mid + conv_out 2 frames;
    # the residual stacks add nothing to the future
    assert stream.lookahead == 3
    # frames 0-2 need tokens 0..2, frame 3 (the last of token 0) token 3 as well
    assert stream.final_frames(2) == 0 and stream.final_frames(3) == 3
    assert stream.final_frames(4) == 7


def test_causal_decoder_frames_ignore_tokens_past_the_lookahead() -> None:
    """Property: changing token k changes no frame of a token before k - 3 (any depth of past)."""
    torch.manual_seed(0)
    tok = MotionTokenizer(TokenizerConfig(width=8, latent_dim=8, depth=3, causal_decoder=True))
    tok.eval()
    toks = _random_tokens(tok, 30, seed=3)
    base = tok.decode({p: t[None] for p, t in toks.items()})[0]
    for k in (10, 20, 29):
        changed = {p: t.clone() for p, t in toks.items()}
        for p, K in tok.vocab_sizes.items():
            changed[p][k] = (changed[p][k] + 1) % K
        out = tok.decode({p: t[None] for p, t in changed.items()})[0]
        first = int(torch.nonzero((out != base).any(-1))[0, 0])
        assert first // 4 == k - 3  # the first affected frame belongs to token k - 3


def test_causal_streaming_equals_batch(tiny_tokenizer: MotionTokenizer) -> None:
    torch.manual_seed(1)
    tok = MotionTokenizer(TokenizerConfig(width=8, latent_dim=8, depth=2, causal_decoder=True))
    tok.eval()
    toks = _random_tokens(tok, 25, seed=5)
    full = tok.decode({p: t[None] for p, t in toks.items()})[0].numpy()
    stream = StreamingDecoder(tok)
    got = [stream.push({p: t[s : s + 1] for p, t in toks.items()}) for s in range(25)]
    assert sum(len(g) for g in got) == stream.final_frames(25) > 0
    got.append(stream.finish())
    np.testing.assert_allclose(np.concatenate(got), full, atol=1e-5)


def _gated_tokenizer(seed: int = 2) -> MotionTokenizer:
    """A causal tokenizer with a hold gate that opens and closes (random gate weights)."""
    torch.manual_seed(seed)
    cfg = TokenizerConfig(width=8, latent_dim=8, depth=2, causal_decoder=True, hold_gate=True)
    tok = MotionTokenizer(cfg).eval()
    with torch.no_grad():
        for part in tok.parts.values():
            part.decoder.gate_out.weight.normal_(0.0, 20.0)
            part.decoder.gate_out.bias.zero_()
    return tok


@pytest.mark.parametrize("chunk", [1, 4])
def test_hold_gated_streaming_equals_batch_and_keeps_the_lookahead(chunk: int) -> None:
    tok = _gated_tokenizer()
    toks = _random_tokens(tok, 25, seed=6)
    full = tok.decode({p: t[None] for p, t in toks.items()})[0].numpy()
    _, gates = tok.decode_proposals({p: t[None] for p, t in toks.items()})
    g = torch.cat(list(gates.values()), -1)
    assert (g > 0.9).any() and (g < 0.1).any()  # the recurrence really holds and passes
    stream = StreamingDecoder(tok)
    assert stream.lookahead == 3
    got = [stream.push({p: t[s : s + chunk] for p, t in toks.items()}) for s in range(0, 25, chunk)]
    got.append(stream.finish())
    np.testing.assert_allclose(np.concatenate(got), full, atol=1e-5)


def test_hold_gated_frames_ignore_tokens_past_the_lookahead() -> None:
    """The recurrence is causal: token k still changes no frame of a token before k - 3."""
    tok = _gated_tokenizer(seed=3)
    toks = _random_tokens(tok, 30, seed=7)
    base = tok.decode({p: t[None] for p, t in toks.items()})[0]
    changed = {p: t.clone() for p, t in toks.items()}
    for p, K in tok.vocab_sizes.items():
        changed[p][20] = (changed[p][20] + 1) % K
    out = tok.decode({p: t[None] for p, t in changed.items()})[0]
    assert int(torch.nonzero((out != base).any(-1))[0, 0]) // 4 == 17
