from __future__ import annotations

import pytest
import torch

from robostar_core.pyramid import PyramidError
from robostar_generator.tokenizer import (
    BODY_LEVELS,
    FSQ,
    HAND_LEVELS,
    EmptyBatchError,
    ShapeError,
    TokenIndexError,
    build_pyramid,
    pool_intervals,
    scale_lengths,
)
from robostar_generator.tokenizer.pyramid import pooling_matrix


def test_scale_lengths_paper_rule() -> None:
    assert scale_lengths(10) == [2, 3, 5, 10]
    assert scale_lengths(16) == [2, 4, 8, 16]
    assert scale_lengths(1) == [1, 1, 1, 1]
    assert scale_lengths(9, (8, 4, 2, 1)) == [2, 3, 5, 9]
    assert scale_lengths(7, (3, 1)) == [3, 7]


@pytest.mark.parametrize("divisors", [(), (4, 8, 1), (8, 4, 2), (2, 2, 1), (0, 1)])
def test_bad_divisors(divisors: tuple) -> None:
    with pytest.raises(PyramidError, match="divisors"):
        scale_lengths(10, divisors)


def test_scale_lengths_empty_raises() -> None:
    with pytest.raises(PyramidError, match="0"):
        scale_lengths(0)


def test_pool_intervals_hand_computed_non_divisible() -> None:
    # L = 10, L_m = 3: a_r = floor(10 r / 3) = 0, 3, 6; b_r = ceil(10 (r+1) / 3) = 4, 7, 10
    assert pool_intervals(10, 3) == [(0, 4), (3, 7), (6, 10)]
    assert pool_intervals(10, 2) == [(0, 5), (5, 10)]
    assert pool_intervals(10, 5) == [(0, 2), (2, 4), (4, 6), (6, 8), (8, 10)]
    # L = 7, L_m = 4: a = 0, 1, 3, 5; b = 2, 4, 6, 7
    assert pool_intervals(7, 4) == [(0, 2), (1, 4), (3, 6), (5, 7)]


def test_pooling_matrix_matches_torch_adaptive_pool() -> None:
    torch.manual_seed(0)
    for L in range(1, 23):
        for Lm in range(1, L + 1):
            x = torch.randn(3, L)
            ref = torch.nn.functional.adaptive_avg_pool1d(x[None], Lm)[0]
            assert torch.allclose(x @ pooling_matrix(L, Lm).T, ref, atol=1e-6)


def _quantizers() -> dict[str, FSQ]:
    return {"body": FSQ(BODY_LEVELS), "left_hand": FSQ(HAND_LEVELS)}


def test_build_pyramid_hand_computed() -> None:
    # dim-0 digits k over L = 10 (codes -1, -1/3, 1/3, 1 for k = 0..3); dims 1, 2 fixed at
    # digits 2 and 5 (id offset 2*4 + 5*16 = 88), so only dim 0 changes under pooling.
    k = [3, 3, 0, 2, 0, 0, 3, 3, 1, 1]
    # codes: 1, 1, -1, 1/3, -1, -1, 1, 1, -1/3, -1/3
    # L_2 (d=8): [0,5) mean 1/15 -> 1/3 (k=2); [5,10) mean 1/15 -> k=2
    # L_3 (d=4): [0,4) mean 1/3 -> k=2; [3,7) mean -1/6 -> -1/3 (k=1); [6,10) mean 1/3 -> k=2
    # L_5 (d=2): [0,2) 1 -> 3; [2,4) -1/3 -> 1; [4,6) -1 -> 0; [6,8) 1 -> 3; [8,10) -1/3 -> 1
    ids = torch.tensor([k]) + 88
    pyr = build_pyramid({"body": ids}, [10], {"body": FSQ(BODY_LEVELS)})
    got = [s["body"][0].tolist() for s in pyr.scales]
    assert got == [
        [2 + 88, 2 + 88],
        [2 + 88, 1 + 88, 2 + 88],
        [3 + 88, 1 + 88, 0 + 88, 3 + 88, 1 + 88],
        [k_ + 88 for k_ in k],
    ]
    assert [int(n[0]) for n in pyr.lengths] == [2, 3, 5, 10]
    assert pyr.divisors == (8, 4, 2, 1)


def test_build_pyramid_batched_uses_each_samples_own_length() -> None:
    torch.manual_seed(3)
    qs = _quantizers()
    L = [10, 7, 1]
    toks = {p: torch.randint(0, q.codebook_size, (3, 10)) for p, q in qs.items()}
    pyr = build_pyramid(toks, L, qs, pad_id=-1)
    for b, n in enumerate(L):
        single = build_pyramid({p: t[b : b + 1, :n] for p, t in toks.items()}, [n], qs)
        for m, scale in enumerate(pyr.scales):
            Lm = scale_lengths(n)[m]
            assert int(pyr.lengths[m][b]) == Lm
            assert pyr.masks[m][b].sum() == Lm and pyr.masks[m][b, :Lm].all()
            for p in qs:
                assert torch.equal(scale[p][b, :Lm], single.scales[m][p][0])
                assert (scale[p][b, Lm:] == -1).all()
    # finest scale copies the tokens exactly
    for p in qs:
        assert torch.equal(pyr.scales[-1][p][0], toks[p][0])
    # padding past a sample's length never influences it
    toks2 = {p: t.clone() for p, t in toks.items()}
    toks2["body"][1, 7:] = 0
    pyr2 = build_pyramid(toks2, L, qs, pad_id=-1)
    for m in range(4):
        assert torch.equal(pyr2.scales[m]["body"], pyr.scales[m]["body"])
    assert [s["body"].shape[0] for s in pyr.sample(1)] == [1, 2, 4, 7]


def test_constant_sequence_is_constant_at_every_scale() -> None:
    qs = _quantizers()
    toks = {"body": torch.full((1, 13), 57), "left_hand": torch.full((1, 13), 191)}
    pyr = build_pyramid(toks, [13], qs)
    for s in pyr.scales:
        assert (s["body"] == 57).all() and (s["left_hand"] == 191).all()


def test_build_pyramid_bad_input() -> None:
    qs = _quantizers()
    good = {p: torch.zeros(2, 5, dtype=torch.long) for p in qs}
    with pytest.raises(EmptyBatchError, match="0"):
        build_pyramid(good, [5, 0], qs)
    with pytest.raises(EmptyBatchError, match="6"):
        build_pyramid(good, [5, 6], qs)
    with pytest.raises(ShapeError, match="lengths"):
        build_pyramid(good, [5], qs)
    with pytest.raises(ShapeError, match="right_hand"):
        build_pyramid({**good, "right_hand": good["body"]}, [5, 5], qs)
    bad = {**good, "body": torch.tensor([[0, 1, 2, 96, 0], [0] * 5])}
    with pytest.raises(TokenIndexError, match="96"):
        build_pyramid(bad, [5, 5], qs)
    # an out-of-vocab id past the valid length is padding and ignored
    build_pyramid(bad, [3, 5], qs)
