"""Cross-scale alignment j(t) = floor(t L_k / L_m), gates and the context H_m."""

from __future__ import annotations

import pytest
import torch

from robostar_generator.model import CrossScaleContext, LengthRangeError, align, alignment_indices


def test_alignment_indices_hand_computed() -> None:
    idx = alignment_indices(torch.tensor([2, 3, 1]), torch.tensor([4, 7, 5]), 7)
    assert idx[0, :4].tolist() == [0, 0, 1, 1]
    assert idx[1].tolist() == [0, 0, 0, 1, 1, 2, 2]  # floor(3t/7)
    assert idx[2, :5].tolist() == [0] * 5
    # padding positions (t >= L_m) stay inside the source sequence
    assert int(idx[0].max()) <= 1 and int(idx[2].max()) == 0


def test_alignment_is_monotone_and_covers_every_source() -> None:
    for L_k in range(1, 12):
        for L_m in range(L_k, 30):
            j = alignment_indices(torch.tensor([L_k]), torch.tensor([L_m]), L_m)[0]
            assert j[0] == 0 and torch.all(j[1:] >= j[:-1])
            assert set(j.tolist()) == set(range(L_k))  # zero-order hold repeats every source


def test_align_gathers_rows() -> None:
    E = torch.arange(2 * 3 * 2, dtype=torch.float32).view(2, 3, 2)
    out = align(E, torch.tensor([3, 2]), torch.tensor([6, 4]), 6)
    assert torch.equal(out[0], E[0, [0, 0, 1, 1, 2, 2]])
    assert torch.equal(out[1, :4], E[1, [0, 0, 1, 1]])


def test_gates_start_at_half_and_normalise() -> None:
    ctx = CrossScaleContext(4, 8)
    assert torch.all(torch.sigmoid(ctx.gate_logits) == 0.5)
    for m in range(1, 4):
        w = ctx.gates(m)
        assert w.shape == (m,)
        assert torch.allclose(w, torch.full((m,), 1.0 / m))
    with torch.no_grad():
        ctx.gate_logits[3, :3] = torch.tensor([2.0, -1.0, 0.0])
    g = torch.sigmoid(torch.tensor([2.0, -1.0, 0.0]))
    assert torch.allclose(ctx.gates(3), g / g.sum())
    assert torch.isclose(ctx.gates(3).sum(), torch.tensor(1.0))


def test_context_is_projected_normalised_mean_at_init() -> None:
    torch.manual_seed(0)
    ctx = CrossScaleContext(3, 4)
    E0, E1 = torch.randn(1, 1, 4), torch.randn(1, 2, 4)
    L = [torch.tensor([1]), torch.tensor([2])]
    H = ctx(2, [E0, E1], L, torch.tensor([4]), 4)
    expect = ctx.proj[2](0.5 * E0[:, [0, 0, 0, 0]] + 0.5 * E1[:, [0, 0, 1, 1]])
    assert torch.allclose(H, expect, atol=1e-6)
    assert ctx.proj[2].bias is None


def test_coarsest_scale_repeats_the_projected_seed() -> None:
    ctx = CrossScaleContext(2, 4)
    H = ctx(0, [], [], torch.tensor([3, 1]), 3)
    assert H.shape == (2, 3, 4)
    assert torch.allclose(H, ctx.proj[0](ctx.seed).expand(2, 3, 4))


def test_gate_logits_receive_gradients() -> None:
    ctx = CrossScaleContext(3, 4)
    E = [torch.randn(1, 1, 4), torch.randn(1, 2, 4)]
    ctx(2, E, [torch.tensor([1]), torch.tensor([2])], torch.tensor([4]), 4).sum().backward()
    assert ctx.gate_logits.grad[2, :2].abs().sum() > 0
    assert ctx.gate_logits.grad[2, 2:].abs().sum() == 0  # only k < m is used


def test_bad_lengths_raise() -> None:
    with pytest.raises(LengthRangeError, match="must be >= 1"):
        alignment_indices(torch.tensor([0]), torch.tensor([3]), 3)
    with pytest.raises(LengthRangeError, match="preceding contexts"):
        CrossScaleContext(3, 4)(2, [], [], torch.tensor([2]), 2)
