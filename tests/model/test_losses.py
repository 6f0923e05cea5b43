"""Appendix A.3 loss weights and terms."""

from __future__ import annotations

import math

import pytest
import torch

from robostar_generator.model.length import LengthPredictor
from robostar_generator.model.losses import (
    PAPER_SCALE_WEIGHTS,
    default_scale_weights,
    masked_token_ce,
    normalised_scale_weights,
    symmetric_info_nce,
    total_loss,
)

from ._helpers import random_pyramid, tiny_network


def test_paper_scale_weights_and_normaliser() -> None:
    assert default_scale_weights(4) == PAPER_SCALE_WEIGHTS == (1.25, 1.10, 1.00, 1.25)
    assert sum(PAPER_SCALE_WEIGHTS) == pytest.approx(4.60)
    w = normalised_scale_weights(PAPER_SCALE_WEIGHTS)
    assert torch.allclose(w, torch.tensor([1.25, 1.10, 1.00, 1.25]) / 4.60)


@pytest.mark.parametrize("M", [1, 2, 3, 5, 6])
def test_generalised_scale_weights(M: int) -> None:
    w = default_scale_weights(M)
    assert len(w) == M and all(x > 0 for x in w)
    assert torch.isclose(normalised_scale_weights(w).sum(), torch.tensor(1.0))
    if M > 1:
        assert w[0] == w[-1] == 1.25


def test_total_loss_hand_computed() -> None:
    ce = [
        {
            "body": torch.tensor(float(1 + m)),
            "left_hand": torch.tensor(2.0),
            "right_hand": torch.tensor(4.0),
        }
        for m in range(4)
    ]
    got = total_loss(
        ce,
        scale_weights=PAPER_SCALE_WEIGHTS,
        part_weights={"body": 1.0, "left_hand": 0.625, "right_hand": 0.625},
        length_loss=torch.tensor(3.0),
        contrastive_loss=torch.tensor(5.0),
    )
    token = sum(w * ((1 + m) + 0.625 * 2 + 0.625 * 4) for m, w in enumerate(PAPER_SCALE_WEIGHTS))
    assert got.item() == pytest.approx(token / 4.60 + 0.20 * 3 + 0.03 * 5)


def test_network_total_matches_its_terms() -> None:
    net = tiny_network()
    L = torch.tensor([13, 6, 2])
    out = net(net.backbone.encode(["x", "y z", "w"]), random_pyramid(net.config, L), L)
    w = [x / 4.60 for x in PAPER_SCALE_WEIGHTS]
    token = sum(
        w[m] * (c["body"] + 0.625 * c["left_hand"] + 0.625 * c["right_hand"])
        for m, c in enumerate(out.token_ce)
    )
    expect = token + 0.20 * out.length + 0.03 * out.contrastive
    assert out.total.item() == pytest.approx(expect.item(), rel=1e-6)


def test_masked_ce_ignores_padding_and_has_no_smoothing() -> None:
    logits = torch.randn(2, 5, 7)
    target = torch.randint(7, (2, 5))
    valid = torch.tensor([[1, 1, 1, 0, 0], [1, 0, 0, 0, 0]], dtype=torch.bool)
    a = masked_token_ce(logits, target, valid)
    logits2 = logits.clone()
    logits2[~valid] = 100 * torch.randn_like(logits2[~valid])
    assert torch.allclose(a, masked_token_ce(logits2, target, valid))
    lp = logits.log_softmax(-1).gather(-1, target[..., None])[..., 0]
    assert a.item() == pytest.approx(-lp[valid].mean().item(), rel=1e-6)


def test_length_loss_is_label_smoothed_ce() -> None:
    pred = LengthPredictor(4, 8, max_tokens=100)
    logits = torch.randn(3, 100)
    L = torch.tensor([1, 50, 100])
    q = torch.full((3, 100), 0.02 / 100)
    q[torch.arange(3), L - 1] += 0.98
    expect = -(q * logits.log_softmax(-1)).sum(-1).mean()
    assert pred.loss(logits, L, smoothing=0.02).item() == pytest.approx(expect.item(), rel=1e-6)
    assert pred.predict(logits).tolist() == (logits.argmax(-1) + 1).tolist()


def test_info_nce_symmetric_and_bounds() -> None:
    t = torch.randn(4, 6)
    m = torch.randn(4, 6)
    assert torch.allclose(symmetric_info_nce(t, m, 0.07), symmetric_info_nce(m, t, 0.07))
    assert symmetric_info_nce(t[:1], m[:1], 0.07).item() == pytest.approx(0.0, abs=1e-6)
    eye = torch.eye(4, 6)
    assert symmetric_info_nce(eye, eye, 0.07).item() < 1e-5  # aligned pairs, orthogonal others
    # identical embeddings for all: log B
    same = torch.ones(4, 6)
    assert symmetric_info_nce(same, same, 0.07).item() == pytest.approx(math.log(4), rel=1e-5)


def test_motion_embedding_part_weights() -> None:
    net = tiny_network()
    fin = {
        "body": torch.tensor([[1, 2, 0]]),
        "left_hand": torch.tensor([[3, 4, 0]]),
        "right_hand": torch.tensor([[5, 6, 0]]),
    }
    got = net.motion_embedding(fin, torch.tensor([2]))
    E = net.token_embed
    expect = sum(
        w * E[p](fin[p][0, :2]).mean(0)
        for w, p in zip((0.2, 0.4, 0.4), ("body", "left_hand", "right_hand"), strict=True)
    )
    assert torch.allclose(got[0], expect, atol=1e-6)
