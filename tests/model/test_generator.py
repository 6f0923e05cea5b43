"""The next-scale network: causality, scale isolation, KV cache, single-scale mode, inputs."""

from __future__ import annotations

import pytest
import torch

from robostar_generator.model import LengthRangeError, TokenRangeError, batch_scale_lengths
from robostar_generator.model.config import PARTS

from ._helpers import random_pyramid, tiny_network


def test_scale_lengths_follow_the_paper() -> None:
    got = batch_scale_lengths(torch.tensor([13, 8, 1, 100]), (8, 4, 2, 1))
    assert [g.tolist() for g in got] == [
        [2, 1, 1, 13],
        [4, 2, 1, 25],
        [7, 4, 1, 50],
        [13, 8, 1, 100],
    ]


def _logits(net, enc, pyr, L):
    return [lg for _, _, lg in net.teacher_forced(enc, pyr, L)]


def test_changing_a_future_token_never_changes_an_earlier_logit() -> None:
    net = tiny_network().eval()
    L = torch.tensor([16, 11])
    enc = net.backbone.encode(["hello there", "x"])
    pyr = random_pyramid(net.config, L)
    base = _logits(net, enc, pyr, L)
    m, t = 3, 6  # finest scale, change token at position t
    pyr2 = [{p: v.clone() for p, v in s.items()} for s in pyr]
    for p in PARTS:
        pyr2[m][p][:, t] = (pyr2[m][p][:, t] + 7) % net.config.vocab_sizes[p]
    new = _logits(net, enc, pyr2, L)
    for p in PARTS:
        # logits at positions <= t predict tokens <= t and saw only tokens < t
        assert torch.equal(new[m][p][:, : t + 1], base[m][p][:, : t + 1])
        assert not torch.allclose(new[m][p][:, t + 1 :], base[m][p][:, t + 1 :])
        for k in range(m):  # coarser scales never see a finer one
            assert torch.equal(new[k][p], base[k][p])


def test_coarser_scale_changes_reach_finer_scales_only() -> None:
    net = tiny_network().eval()
    L = torch.tensor([16])
    enc = net.backbone.encode(["hello"])
    pyr = random_pyramid(net.config, L)
    base = _logits(net, enc, pyr, L)
    pyr2 = [{p: v.clone() for p, v in s.items()} for s in pyr]
    pyr2[1]["body"][:, 0] = (pyr2[1]["body"][:, 0] + 1) % 96
    new = _logits(net, enc, pyr2, L)
    assert torch.equal(new[0]["body"], base[0]["body"])
    assert torch.equal(new[1]["body"][:, :1], base[1]["body"][:, :1])
    assert not torch.allclose(new[2]["body"], base[2]["body"])  # through H_m
    assert not torch.allclose(new[3]["left_hand"], base[3]["left_hand"])


def test_padding_never_influences_valid_logits() -> None:
    net = tiny_network().eval()
    L = torch.tensor([16, 5])
    enc = net.backbone.encode(["a", "b"])
    pyr = random_pyramid(net.config, L)
    base = _logits(net, enc, pyr, L)
    pyr2 = [{p: v.clone() for p, v in s.items()} for s in pyr]
    lens = batch_scale_lengths(L, net.config.divisors)
    for s, n in zip(pyr2, lens, strict=True):
        for p in PARTS:
            s[p][1, int(n[1]) :] = 0
    new = _logits(net, enc, pyr2, L)
    for lg_b, lg_n, n in zip(base, new, lens, strict=True):
        for p in PARTS:
            assert torch.allclose(lg_b[p][1, : int(n[1])], lg_n[p][1, : int(n[1])], atol=1e-6)


@pytest.mark.parametrize("divisors", [(8, 4, 2, 1), (1,), (3, 1)])
def test_kv_cache_decoding_equals_uncached_token_for_token(divisors) -> None:
    net = tiny_network(seed=1, divisors=divisors).eval()
    enc = net.backbone.encode(["the quick brown fox", "hi", "ünïcödé 42"])
    L = torch.tensor([11, 4, 1])
    cached = net.decode(enc, L, use_cache=True)
    plain = net.decode(enc, L, use_cache=False)
    assert len(cached) == len(divisors)
    for a, b in zip(cached, plain, strict=True):
        for p in PARTS:
            assert torch.equal(a[p], b[p])


def test_batched_decoding_equals_one_by_one_and_is_deterministic() -> None:
    net = tiny_network(seed=2).eval()
    texts, L = ["one two", "three", "four five six"], torch.tensor([9, 3, 13])
    batch = net.decode(net.backbone.encode(texts), L)
    again = net.decode(net.backbone.encode(texts), L)
    lens = batch_scale_lengths(L, net.config.divisors)
    for b in range(3):
        single = net.decode(net.backbone.encode([texts[b]]), L[b : b + 1])
        for m, n in enumerate(lens):
            for p in PARTS:
                k = int(n[b])
                assert torch.equal(batch[m][p][b, :k], single[m][p][0, :k])
                assert torch.equal(batch[m][p], again[m][p])


def test_single_scale_mode_trains_and_decodes() -> None:
    net = tiny_network(divisors=(1,))
    assert net.config.num_scales == 1 and net.scale_weights == (1.0,)
    L = torch.tensor([9, 4])
    enc = net.backbone.encode(["a", "b"])
    out = net(enc, random_pyramid(net.config, L), L, step=10**5)
    assert len(out.token_ce) == 1 and torch.isfinite(out.total)
    out.total.backward()
    assert net.cross_scale.seed.grad is not None
    tokens = net.eval().decode(enc, L)
    assert len(tokens) == 1 and tokens[0]["body"].shape == (2, 9)


def test_one_shared_state_three_heads() -> None:
    net = tiny_network()
    assert {p: h.out_features for p, h in net.heads.items()} == {
        "body": 96,
        "left_hand": 192,
        "right_hand": 192,
    }
    assert {p: e.num_embeddings for p, e in net.token_embed.items()} == {
        "body": 96,
        "left_hand": 192,
        "right_hand": 192,
    }


def test_bad_tokens_and_lengths_raise() -> None:
    net = tiny_network()
    enc = net.backbone.encode(["a"])
    L = torch.tensor([8])
    pyr = random_pyramid(net.config, L)
    pyr[2]["left_hand"][0, 0] = 192
    with pytest.raises(TokenRangeError, match="left_hand"):
        net(enc, pyr, L)
    with pytest.raises(TokenRangeError, match="scales"):
        net(enc, pyr[:2], L)
    with pytest.raises(LengthRangeError, match=r"\[1, 24\]"):
        net(enc, random_pyramid(net.config, torch.tensor([25])), torch.tensor([25]))
    with pytest.raises(LengthRangeError):
        net.decode(enc, torch.tensor([0]))


def test_length_prediction_in_range() -> None:
    net = tiny_network().eval()
    L = net.predict_lengths(net.backbone.encode(["a", "b c"]))
    assert L.shape == (2,) and int(L.min()) >= 1 and int(L.max()) <= 24


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wavefront_decoding_gives_the_scale_order_tokens(seed: int) -> None:
    """Decoding each position as soon as its coarse dependencies exist changes nothing."""
    net = tiny_network(seed).eval()
    enc = net.backbone.encode(["hello there friend", "good", "a b c d e f"])
    for L in ([5, 17, 24], [1, 2, 3], [24, 24, 9]):
        lengths = torch.tensor(L)
        ref = {(s.scale, s.position): s.tokens for s in net.iter_decode(enc, lengths)}
        order = [(s.scale, s.position, s.tokens) for s in net.iter_decode_wavefront(enc, lengths)]
        assert sorted(ref) == sorted((m, t) for m, t, _ in order)
        for m, t, tok in order:
            for p in tok:
                assert torch.equal(ref[(m, t)][p], tok[p]), (L, m, t, p)
        # the first finest token comes after a handful of coarse ones, not all of them
        first_finest = next(i for i, (m, _, _) in enumerate(order) if m == 3)
        coarse_total = sum(int(-(-max(L) // d)) for d in (8, 4, 2))
        assert first_finest <= 3 < coarse_total or max(L) <= 2


def _count_memory_projections(net) -> list[int]:
    """A counter of calls to the decoder's cross-attention key/value projections."""
    calls = [0]
    for layer in net.decoder.layers:
        layer.cross_attn.kv.register_forward_hook(lambda *_: calls.__setitem__(0, calls[0] + 1))
    return calls


def test_the_memory_is_projected_once_per_sentence_not_once_per_scale() -> None:
    """The cross-attention keys/values of the text (and cue) memory are the same for every
    scale: scale order and wavefront order project them once per decoder layer."""
    net = tiny_network(seed=3).eval()
    enc = net.backbone.encode(["the quick brown fox", "hi"])
    calls = _count_memory_projections(net)
    net.decode(enc, torch.tensor([13, 6]))
    assert calls[0] == len(net.decoder.layers)
    calls[0] = 0
    list(net.iter_decode_wavefront(enc, torch.tensor([13, 6])))
    assert calls[0] == len(net.decoder.layers)


def test_padded_memory_rows_never_change_the_tokens() -> None:
    """Only real memory rows are projected: garbage in a padded row changes nothing."""
    net = tiny_network(seed=4).eval()
    enc = net.backbone.encode(["a much longer sentence than the other", "b"])
    L = torch.tensor([9, 7])
    assert not bool(enc.mask.all())
    ref = net.decode(enc, L)
    hidden = enc.hidden.clone()
    hidden[~enc.mask] = 1e6
    noisy = type(enc)(hidden, enc.mask, enc.truncated)
    for a, b in zip(ref, net.decode(noisy, L), strict=True):
        for p in PARTS:
            assert torch.equal(a[p], b[p])
    kv_full = net.decoder.memory_kv(enc.hidden)
    kv_real = net.decoder.memory_kv(noisy.hidden, noisy.mask)
    keep = enc.mask[:, None, :, None]  # (B, 1, S, 1)
    for (kf, vf), (kr, vr) in zip(kv_full, kv_real, strict=True):
        assert torch.allclose(kf * keep, kr, atol=1e-5) and torch.allclose(vf * keep, vr, atol=1e-5)


def test_a_teacher_forced_prefix_is_kept_and_conditions_the_finer_scales() -> None:
    """iter_decode(prefix=...) takes the given coarse scales as decoded: they come back
    unchanged, the finest scale is what the model predicts from them (the scale-order
    decode of those same tokens, position for position), and bad prefixes raise."""
    net = tiny_network(seed=5).eval()
    enc = net.backbone.encode(["the quick brown fox", "hi"])
    L = torch.tensor([13, 6])
    free = net.decode(enc, L)
    forced_src = random_pyramid(net.config, L, seed=3)
    for k in (1, 2, 3):
        out = net.decode(enc, L, prefix=forced_src[:k])
        lens = batch_scale_lengths(L, net.config.divisors)
        for m in range(k):
            for p in PARTS:
                for b in range(2):
                    n = int(lens[m][b])
                    assert torch.equal(out[m][p][b, :n], forced_src[m][p][b, :n])
        # forcing a scale to what the model itself decoded changes nothing downstream
        same = net.decode(enc, L, prefix=free[:k])
        for a, c in zip(same, free, strict=True):
            for p in PARTS:
                assert torch.equal(a[p], c[p])
    assert any(
        not torch.equal(net.decode(enc, L, prefix=forced_src[:3])[3][p], free[3][p]) for p in PARTS
    )
    with pytest.raises(TokenRangeError, match="nothing to decode"):
        net.decode(enc, L, prefix=forced_src)
    bad = [{p: v.clone() for p, v in forced_src[0].items()}]
    bad[0]["body"][0, 0] = net.config.vocab_sizes["body"]
    with pytest.raises(TokenRangeError):
        net.decode(enc, L, prefix=bad)


def test_a_teacher_forced_prefix_under_guidance() -> None:
    """With classifier-free guidance both halves of the batch read the given coarse ids."""
    from robostar_generator.model import Sampling

    net = tiny_network(seed=6).eval()
    enc = net.backbone.encode(["one two three", "four"])
    uncond = net.backbone.encode([""])
    L = torch.tensor([9, 5])
    guided = Sampling(guidance=2.0)
    free = net.decode(enc, L, sampling=guided, uncond=uncond)
    same = net.decode(enc, L, sampling=guided, uncond=uncond, prefix=free[:2])
    for a, c in zip(same, free, strict=True):
        for p in PARTS:
            assert torch.equal(a[p], c[p])
