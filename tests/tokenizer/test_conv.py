"""The residual blocks' dilated convolution: the oneDNN route for one sequence on the CPU."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from robostar_generator.tokenizer.conv import ResBlock, _dilated_conv


@pytest.mark.parametrize("dilation", [1, 3, 9])
@pytest.mark.parametrize("batch", [1, 2])
@pytest.mark.parametrize("frames", [3, 12, 200])
def test_dilated_conv_equals_the_module(dilation: int, batch: int, frames: int) -> None:
    torch.manual_seed(dilation + batch)
    conv = nn.Conv1d(16, 16, 3, dilation=dilation)
    x = torch.randn(batch, 16, frames + 2 * dilation)
    assert torch.allclose(_dilated_conv(conv, x), conv(x), atol=1e-5)


def test_a_one_sequence_block_trains_like_a_batched_one() -> None:
    """Gradients through the oneDNN route (batch 1) equal those of the module's (batch 2)."""
    torch.manual_seed(0)
    block = ResBlock(8, 3, causal=True)
    x = torch.randn(1, 8, 10, requires_grad=True)
    mask = torch.ones(1, 1, 10)
    block(x, mask).square().sum().backward()
    one = (x.grad.clone(), block.conv1.weight.grad.clone())
    x.grad = None
    block.zero_grad()
    pair = torch.cat([x, torch.zeros_like(x)])  # a second, all-zero sample adds nothing
    block(pair, torch.cat([mask, mask])).square().sum().backward()
    assert torch.allclose(one[0], x.grad, atol=1e-5)
    assert torch.allclose(one[1], block.conv1.weight.grad, atol=1e-5)
