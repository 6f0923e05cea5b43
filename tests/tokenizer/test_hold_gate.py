"""The hold recurrence y_t = g_t y_{t-1} + (1 - g_t) p_t (tokenizer.hold_gate)."""

from __future__ import annotations

import pytest
import torch

from robostar_generator.tokenizer.hold_gate import apply_hold


def test_a_closed_gate_holds_the_previous_frame_exactly_and_an_open_one_passes() -> None:
    p = torch.randn(2, 6, 5)
    gate = torch.tensor([0.0, 1.0, 1.0, 0.0, 1.0, 0.0])[None, :, None].expand(2, 6, 1)
    y = apply_hold(p, gate)
    for t, src in enumerate([0, 0, 0, 3, 3, 5]):  # closed: the last open frame's proposal
        torch.testing.assert_close(y[:, t], p[:, src], rtol=0, atol=0)


def test_a_constant_gate_is_an_exponential_filter_started_from_previous() -> None:
    p = torch.ones(1, 4, 1)
    y = apply_hold(p, torch.full((1, 4, 1), 0.5), previous=torch.zeros(1, 1))
    torch.testing.assert_close(y[0, :, 0], torch.tensor([0.5, 0.75, 0.875, 0.9375]))


def test_splitting_the_sequence_and_carrying_the_last_frame_changes_nothing() -> None:
    torch.manual_seed(0)
    p, g = torch.randn(3, 20, 4), torch.rand(3, 20, 4)
    whole = apply_hold(p, g)
    first = apply_hold(p[:, :7], g[:, :7])
    rest = apply_hold(p[:, 7:], g[:, 7:], previous=first[:, -1])
    torch.testing.assert_close(torch.cat([first, rest], 1), whole)


def test_gradients_reach_gate_and_proposal_and_shapes_are_checked() -> None:
    p = torch.randn(1, 5, 2, requires_grad=True)
    g = torch.full((1, 5, 1), 0.3, requires_grad=True)
    apply_hold(p, g).sum().backward()
    assert p.grad.abs().sum() > 0 and g.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="proposal"):
        apply_hold(torch.zeros(5, 2), torch.zeros(5, 1))
