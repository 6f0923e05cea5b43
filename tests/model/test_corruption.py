"""SC / GCC schedules (appendix A.2) and where corruption may and may not act."""

from __future__ import annotations

import pytest
import torch

from robostar_generator.model import ContextCorruption, GeneratorConfigError, schedule

from ._helpers import random_pyramid, tiny_network

VOCAB = {"body": 96, "left_hand": 192, "right_hand": 192}


@pytest.mark.parametrize(
    ("step", "sc", "gcc"),
    [
        (0, 0.0, 0.0),
        (999, 0.0, 0.0),
        (1000, 0.0, 0.0),
        (1999, 0.0, 0.12 * 999 / 5000),
        (2000, 0.0, 0.12 * 1000 / 5000),
        (3500, 0.15 * 1500 / 6000, 0.12 * 2500 / 5000),
        (6000, 0.15 * 4000 / 6000, 0.12),
        (8000, 0.15, 0.12),
        (10**6, 0.15, 0.12),
    ],
)
def test_paper_schedules(step: int, sc: float, gcc: float) -> None:
    c = ContextCorruption()
    assert c.p_sc(step) == pytest.approx(sc)
    assert c.p_gcc(step) == pytest.approx(gcc)


def test_switches_turn_probabilities_off() -> None:
    c = ContextCorruption(self_conditioning=False, context_corruption=False)
    assert c.p_sc(10**5) == 0.0 and c.p_gcc(10**5) == 0.0


def test_negative_step_raises() -> None:
    with pytest.raises(GeneratorConfigError, match="-1"):
        schedule(-1, 0.1, 0, 10)


def _tokens(B: int, L: int, seed: int):
    g = torch.Generator().manual_seed(seed)
    truth = {p: torch.randint(k, (B, L), generator=g) for p, k in VOCAB.items()}
    pred = {p: (t + 1) % VOCAB[p] for p, t in truth.items()}  # differs everywhere
    return truth, pred


def test_self_conditioning_is_one_decision_per_sample_over_all_parts() -> None:
    truth, pred = _tokens(64, 9, 0)
    valid = torch.ones(64, 9, dtype=torch.bool)
    c = ContextCorruption(context_corruption=False, sc_max=0.5, sc_warmup=0, sc_ramp=0)
    out = c(truth, pred, valid, VOCAB, step=0, generator=torch.Generator().manual_seed(1))
    replaced = torch.stack([(out[p] == pred[p]).all(1) for p in VOCAB])  # (3, B)
    kept = torch.stack([(out[p] == truth[p]).all(1) for p in VOCAB])
    assert torch.all(replaced | kept)  # never a partial scale
    assert torch.all(replaced.all(0) | kept.all(0))  # same decision for the three parts
    assert 10 < int(replaced[0].sum()) < 54  # about half of 64 samples


def test_padding_is_never_corrupted() -> None:
    truth, pred = _tokens(16, 10, 2)
    lens = torch.randint(1, 11, (16,), generator=torch.Generator().manual_seed(3))
    valid = torch.arange(10)[None] < lens[:, None]
    c = ContextCorruption(sc_max=1.0, sc_warmup=0, sc_ramp=0, gcc_max=1.0, gcc_warmup=0, gcc_ramp=0)
    out = c(truth, pred, valid, VOCAB, step=0, generator=torch.Generator().manual_seed(4))
    for p in VOCAB:
        assert torch.equal(out[p][~valid], truth[p][~valid])
        assert (out[p][valid] != truth[p][valid]).float().mean() > 0.9
        assert int(out[p].max()) < VOCAB[p] and int(out[p].min()) >= 0


def test_gcc_rate_matches_probability() -> None:
    truth, pred = _tokens(200, 50, 5)
    valid = torch.ones(200, 50, dtype=torch.bool)
    c = ContextCorruption(self_conditioning=False, gcc_warmup=0, gcc_ramp=0)  # p = 0.12
    out = c(truth, pred, valid, VOCAB, step=0, generator=torch.Generator().manual_seed(6))
    # a replaced code equals the old one with probability 1/K, so the observed rate ~ 0.12(1-1/K)
    rate = (out["left_hand"] != truth["left_hand"]).float().mean().item()
    assert rate == pytest.approx(0.12 * (1 - 1 / 192), abs=0.01)


def test_no_corruption_in_eval_mode() -> None:
    net = tiny_network(gcc_max=1.0, gcc_warmup=0, gcc_ramp=0, sc_max=1.0, sc_warmup=0, sc_ramp=0)
    L = torch.tensor([9, 5])
    pyr = random_pyramid(net.config, L)
    enc = net.backbone.encode(["a b", "c"])
    net.eval()
    a = net(enc, pyr, L, step=10**6).total
    b = net(enc, pyr, L, step=0).total
    assert torch.equal(a, b)
    net.train()
    c = net(enc, pyr, L, step=10**6, generator=torch.Generator().manual_seed(0)).total
    assert not torch.isclose(a, c)  # corrupted contexts change the finer scales' losses


def test_finest_scale_supervision_is_never_corrupted() -> None:
    """With everything corrupted the coarsest scale's CE (no context) is unchanged."""
    net = tiny_network(gcc_max=1.0, gcc_warmup=0, gcc_ramp=0)
    L = torch.tensor([9, 5])
    pyr = random_pyramid(net.config, L)
    enc = net.backbone.encode(["a b", "c"])
    net.train()
    hit = net(enc, pyr, L, step=10**6, generator=torch.Generator().manual_seed(0))
    clean = net(enc, pyr, L, step=0)
    assert torch.allclose(hit.token_ce[0]["body"], clean.token_ce[0]["body"])
