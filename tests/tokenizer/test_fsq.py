from __future__ import annotations

import itertools

import pytest
import torch

from robostar_generator.tokenizer import (
    BODY_LEVELS,
    FSQ,
    HAND_LEVELS,
    LevelsError,
    NonFiniteInputError,
    OffGridCodeError,
    ShapeError,
    TokenIndexError,
)


def test_paper_codebook_sizes() -> None:
    assert FSQ(BODY_LEVELS).codebook_size == 96
    assert FSQ(HAND_LEVELS).codebook_size == 192
    assert FSQ(BODY_LEVELS).codebook.shape == (96, 3)


def test_one_source_for_the_codebook_sizes() -> None:
    """The configs' defaults and a default tokenizer agree with the FSQ levels of the layout."""
    from robostar_core.motion import layout
    from robostar_eval.backtranslator import BackTranslatorConfig
    from robostar_generator.model.config import GeneratorConfig
    from robostar_generator.tokenizer import MotionTokenizer, TokenizerConfig

    sizes = layout.codebook_sizes()
    assert sizes == {"body": 96, "left_hand": 192, "right_hand": 192}
    assert MotionTokenizer(TokenizerConfig(width=8, latent_dim=8, depth=1)).vocab_sizes == sizes
    assert GeneratorConfig().vocab_sizes == sizes == BackTranslatorConfig().vocab_sizes
    a = GeneratorConfig()
    a.vocab_sizes["body"] = 7  # one config's change is its own
    assert GeneratorConfig().vocab_sizes == sizes


@pytest.mark.parametrize("levels", [BODY_LEVELS, HAND_LEVELS, (2, 3), (7,)])
def test_index_code_round_trip(levels: tuple[int, ...]) -> None:
    fsq = FSQ(levels)
    ids = torch.arange(fsq.codebook_size)
    codes = fsq.indices_to_codes(ids)
    assert torch.equal(fsq.codes_to_indices(codes), ids)
    assert codes.min() == -1 and codes.max() == 1
    # every code is distinct and the codebook is the full Cartesian grid
    assert torch.unique(codes, dim=0).shape[0] == fsq.codebook_size
    grids = [sorted({round(v, 6) for v in codes[:, j].tolist()}) for j in range(len(levels))]
    assert [len(g) for g in grids] == list(levels)


def test_mixed_radix_is_least_significant_first() -> None:
    fsq = FSQ((4, 4, 6))
    # digits (1, 2, 3) -> 1 + 2*4 + 3*16 = 57
    assert fsq.indices_to_digits(torch.tensor(57)).tolist() == [1, 2, 3]
    code = torch.tensor([2 * 1 / 3 - 1, 2 * 2 / 3 - 1, 2 * 3 / 5 - 1])
    assert fsq.codes_to_indices(code).item() == 57


def test_quantize_matches_digits_and_straight_through() -> None:
    torch.manual_seed(0)
    fsq = FSQ(HAND_LEVELS)
    z = torch.randn(4, 7, 3, requires_grad=True)
    z_hat, ids = fsq.quantize(z)
    assert ids.shape == (4, 7) and ids.dtype == torch.long
    assert ids.min() >= 0 and ids.max() < 192
    assert torch.allclose(z_hat, fsq.indices_to_codes(ids), atol=1e-6)
    # quantization error is at most half a grid step per dimension
    step = 2 / (torch.tensor(HAND_LEVELS) - 1)
    assert ((fsq.bound(z) - z_hat).abs() <= step / 2 + 1e-6).all()
    # straight-through: d z_hat / d z == d tanh(z) / d z
    z_hat.sum().backward()
    assert torch.allclose(z.grad, 1 - torch.tanh(z.detach()) ** 2, atol=1e-6)


def test_quantize_is_idempotent_on_grid() -> None:
    fsq = FSQ(BODY_LEVELS)
    codes = fsq.codebook.clamp(-0.999, 0.999)  # inside tanh range
    _, ids = fsq.quantize(torch.atanh(codes))
    assert torch.equal(ids, torch.arange(96))


def test_commitment_loss_zero_on_grid_and_masked() -> None:
    fsq = FSQ(BODY_LEVELS)
    on_grid = torch.atanh(torch.tensor([[[1 / 3, -1 / 3, 0.2]]]))
    z_hat, _ = fsq.quantize(on_grid)
    assert fsq.commitment_loss(on_grid, z_hat).item() == pytest.approx(0.0, abs=1e-10)
    z = torch.zeros(1, 2, 3)  # tanh(0) = 0: off-grid on the even-level dims
    z[0, 1] = 10.0  # padded position, far from anything
    z_hat, _ = fsq.quantize(z)
    mask = torch.tensor([[True, False]])
    # dims with 4 levels: |0 - (+-1/3)|^2 = 1/9; dim with 6 levels: |0 - (+-0.2)|^2 = 0.04
    expected = (1 / 9 + 1 / 9 + 0.04) / 3
    assert fsq.commitment_loss(z, z_hat, mask).item() == pytest.approx(expected, rel=1e-5)


def test_commitment_loss_gradient_only_to_latent() -> None:
    fsq = FSQ(BODY_LEVELS)
    z = torch.full((2, 3), 0.1, requires_grad=True)
    z_hat, _ = fsq.quantize(z)
    fsq.commitment_loss(z, z_hat).backward()
    assert z.grad is not None and z.grad.abs().sum() > 0


def test_nearest_indices_equals_per_dimension_rounding() -> None:
    torch.manual_seed(1)
    fsq = FSQ(HAND_LEVELS)
    v = torch.rand(500, 3) * 2 - 1
    ids = fsq.nearest_indices(v)
    # brute force over the explicit grid
    best = torch.stack([((fsq.codebook - x) ** 2).sum(-1).argmin() for x in v])
    assert torch.equal(ids, best)
    # on a Cartesian grid the L2-nearest code is the per-dimension nearest level
    half = (torch.tensor(HAND_LEVELS) - 1) / 2
    digits = torch.round((v + 1) * half).long()
    assert torch.equal(ids, (digits * torch.tensor([1, 4, 24])).sum(-1))


@pytest.mark.parametrize("levels", [(), (1, 4), (4, 2.5), (True, 3)])
def test_bad_levels(levels: tuple) -> None:
    with pytest.raises(LevelsError, match="levels"):
        FSQ(levels)


def test_bad_inputs_raise_named_errors() -> None:
    fsq = FSQ(BODY_LEVELS)
    with pytest.raises(TokenIndexError, match="96"):
        fsq.indices_to_codes(torch.tensor([0, 96]))
    with pytest.raises(TokenIndexError, match="-1"):
        fsq.indices_to_codes(torch.tensor([-1]))
    with pytest.raises(TokenIndexError, match="dtype"):
        fsq.indices_to_codes(torch.tensor([0.0]))
    with pytest.raises(ShapeError, match="d_q=3"):
        fsq.quantize(torch.zeros(2, 4))
    with pytest.raises(NonFiniteInputError):
        fsq.quantize(torch.tensor([[0.0, float("nan"), 0.0]]))
    with pytest.raises(OffGridCodeError):
        fsq.codes_to_indices(torch.tensor([0.0, 0.0, 0.0]))
    with pytest.raises(OffGridCodeError):
        fsq.codes_to_indices(torch.tensor([5 / 3, -1.0, -1.0]))


def test_all_level_combinations_cover_vocab() -> None:
    fsq = FSQ((2, 3))
    seen = set()
    for a, b in itertools.product([-2.0, 2.0], [-3.0, 0.0, 3.0]):
        _, i = fsq.quantize(torch.tensor([a, b]))
        seen.add(int(i))
    assert seen == set(range(6))
