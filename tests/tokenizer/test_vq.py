from __future__ import annotations

import pytest
import torch

from robostar_generator.tokenizer import (
    EMAVectorQuantizer,
    NonFiniteInputError,
    ShapeError,
    TokenIndexError,
    build_pyramid,
)


def test_quantize_is_nearest_row_with_straight_through() -> None:
    torch.manual_seed(0)
    vq = EMAVectorQuantizer(8, 4)
    z = torch.randn(3, 5, 4, requires_grad=True)
    z_hat, ids = vq.quantize(z)
    brute = ((z.detach()[..., None, :] - vq.codebook) ** 2).sum(-1).argmin(-1)
    assert torch.equal(ids, brute)
    assert torch.allclose(z_hat, vq.codebook[ids])
    z_hat.sum().backward()
    assert torch.allclose(z.grad, torch.ones_like(z))


def test_first_update_initialises_from_data_then_ema_tracks_cluster_means() -> None:
    torch.manual_seed(1)
    vq = EMAVectorQuantizer(2, 2, decay=0.5, restart_dead=False)
    centres = torch.tensor([[3.0, 0.0], [-3.0, 0.0]])
    data = torch.cat([centres[0] + 0.1 * torch.randn(50, 2), centres[1] + 0.1 * torch.randn(50, 2)])
    _, ids = vq.quantize(data)
    vq.ema_update(data, ids)  # initialisation: rows are data points
    assert bool(vq.initialised)
    assert all(((data - row) ** 2).sum(-1).min() < 1e-12 for row in vq.codebook)
    torch.manual_seed(2)
    for _ in range(30):
        _, ids = vq.quantize(data)
        vq.ema_update(data, ids)
    got = sorted(vq.codebook[:, 0].tolist())
    assert got[0] == pytest.approx(-3.0, abs=0.2) and got[1] == pytest.approx(3.0, abs=0.2)


def test_dead_codes_are_restarted_on_data() -> None:
    torch.manual_seed(3)
    vq = EMAVectorQuantizer(16, 2, decay=0.5, restart_dead=True, dead_threshold=0.5)
    data = torch.randn(64, 2)
    _, ids = vq.quantize(data)
    vq.ema_update(data, ids)
    vq.embed[5] = 1e3  # a code far from everything: never assigned, so it dies
    vq.ema_count[5] = 0.0
    vq.ema_sum[5] = 1e3
    _, ids = vq.quantize(data)
    vq.ema_update(data, ids)
    assert ((data - vq.codebook[5]) ** 2).sum(-1).min() < 1e-12


def test_mask_excludes_padding_from_ema() -> None:
    vq = EMAVectorQuantizer(4, 2, restart_dead=False)
    data = torch.randn(1, 6, 2)
    data[0, 3:] = 1e6
    mask = torch.tensor([[True, True, True, False, False, False]])
    _, ids = vq.quantize(data)
    vq.ema_update(data, ids, mask)
    assert vq.codebook.abs().max() < 100  # initialised from valid rows only


def test_vq_pyramid_and_errors() -> None:
    torch.manual_seed(4)
    vq = EMAVectorQuantizer(8, 3)
    ids = torch.randint(0, 8, (2, 9))
    pyr = build_pyramid({"body": ids}, [9, 5], {"body": vq})
    assert [s["body"].shape[1] for s in pyr.scales] == [2, 3, 5, 9]
    with pytest.raises(TokenIndexError, match="8"):
        vq.indices_to_codes(torch.tensor([8]))
    with pytest.raises(ShapeError, match="dim=3"):
        vq.quantize(torch.zeros(2, 4))
    with pytest.raises(NonFiniteInputError):
        vq.quantize(torch.full((2, 3), float("nan")))
    with pytest.raises(ShapeError, match="decay"):
        EMAVectorQuantizer(8, 3, decay=1.0)
