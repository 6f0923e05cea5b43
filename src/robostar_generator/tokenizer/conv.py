"""Masked temporal convolution stacks of the part tokenizers (T2M-GPT / MotionGPT style).

Every layer zeroes its output at padded time steps, so each sample of a padded batch is
processed exactly as it would be alone (a conv's zero padding and the masked zeros coincide).
Tensors are channel-first: ``x`` (B, C, T), ``mask`` (B, 1, T) float with 1 = valid.

Encoder: conv_in -> [stride-2 conv (k=4) -> residual stack] x stages -> conv_out (to C latent).
Decoder: conv_in -> [residual stack (reversed dilations) -> nearest x2 upsample -> conv] x
stages -> conv_mid -> conv_out. The decoder's receptive field is computed exactly by
:meth:`Decoder.token_reach` (used by the streaming decoder).

A *causal* decoder (``causal=True``) pads its residual blocks' dilated convolutions on the left
only, so they see the past and never the future; the remaining k=3 convolutions stay symmetric
(one step of future each). With two stages its lookahead is 3 finest tokens instead of
``2 + 2 * sum(dilations)`` (9 at depth 2, 22 at depth 3), whatever the depth: the streaming
decoder can emit a frame once the next three tokens exist. Only the decoder is causal; the
encoder runs on complete sequences.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .hold_gate import apply_hold

__all__ = ["Decoder", "Encoder", "ResBlock", "ResStack"]

HOLD_GATE_BIAS = -4.0  # a new gate starts nearly open (sigmoid(-4) = 0.018): the plain decoder


class ResBlock(nn.Module):
    """``x + conv1x1(relu(conv3_dilated(relu(x))))``, masked.

    Symmetric: reaches ``dilation`` steps to each side. Causal: ``2 * dilation`` steps into the
    past and none into the future (left padding only).
    """

    def __init__(self, width: int, dilation: int, *, causal: bool = False) -> None:
        super().__init__()
        self.dilation = dilation
        self.causal = causal
        self.left = 2 * dilation if causal else dilation  # reach into the past [steps]
        self.right = 0 if causal else dilation  # reach into the future [steps]
        self.conv1 = nn.Conv1d(width, width, 3, dilation=dilation)
        self.conv2 = nn.Conv1d(width, width, 1)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        h = F.pad(F.relu(x), (self.left, self.right))
        h = _dilated_conv(self.conv1, h) * mask  # (B, C, T)
        h = self.conv2(F.relu(h))
        return (x + h) * mask


def _dilated_conv(conv: nn.Conv1d, x: torch.Tensor) -> torch.Tensor:
    """``conv(x)``, through oneDNN for a dilated conv of one float32 CPU sequence.

    PyTorch sends a batch-1 CPU convolution of a short input (under 20,480 values) to its
    native kernels, and a dilated one to ``slow_conv_dilated2d``, which is 2-3x slower than
    oneDNN here (0.29 against 0.11 ms at width 128, 12 frames, one thread): that is the streaming
    decoder's every window. Larger batches already take oneDNN. Same result to float rounding.
    """
    if (
        conv.dilation[0] > 1
        and x.shape[0] == 1
        and x.device.type == "cpu"
        and x.dtype == torch.float32
        and torch.backends.mkldnn.is_available()
    ):
        return torch.mkldnn_convolution(
            x, conv.weight, conv.bias, conv.padding, conv.stride, conv.dilation, conv.groups
        )
    return conv(x)


class ResStack(nn.Module):
    """``depth`` residual blocks with dilations ``growth**i`` (reversed in the decoder)."""

    def __init__(
        self, width: int, depth: int, growth: int, *, reverse: bool = False, causal: bool = False
    ) -> None:
        super().__init__()
        dilations = [growth**i for i in range(depth)]
        if reverse:
            dilations = dilations[::-1]
        self.blocks = nn.ModuleList(ResBlock(width, d, causal=causal) for d in dilations)

    @property
    def reach(self) -> tuple[int, int]:
        """Receptive field ``(past, future)`` in steps at this stack's resolution."""
        return sum(b.left for b in self.blocks), sum(b.right for b in self.blocks)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        for block in self.blocks:
            x = block(x, mask)
        return x


class Encoder(nn.Module):
    """(B, d_in, T) normalised part motion -> (B, latent, T / 2**stages) continuous latents H^p.

    ``T`` must be a multiple of ``2**stages`` and each sample's valid length too (the
    tokenizer pads by edge replication before calling).
    """

    def __init__(
        self, d_in: int, width: int, latent: int, *, depth: int, growth: int, stages: int
    ) -> None:
        super().__init__()
        self.conv_in = nn.Conv1d(d_in, width, 3, padding=1)
        self.down = nn.ModuleList(
            nn.Conv1d(width, width, 4, stride=2, padding=1) for _ in range(stages)
        )
        self.stacks = nn.ModuleList(ResStack(width, depth, growth) for _ in range(stages))
        self.conv_out = nn.Conv1d(width, latent, 3, padding=1)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        h = F.relu(self.conv_in(x * mask)) * mask  # (B, W, T)
        for down, stack in zip(self.down, self.stacks, strict=True):
            mask = mask[..., ::2]
            h = down(h) * mask  # (B, W, T/2)
            h = stack(h, mask)
        return self.conv_out(h) * mask  # (B, C, L)


class Decoder(nn.Module):
    """(B, latent, L) latents -> (B, d_out, L * 2**stages) normalised part motion.

    ``causal``: residual stacks see only the past (see the module docstring).
    """

    def __init__(
        self,
        d_out: int,
        width: int,
        latent: int,
        *,
        depth: int,
        growth: int,
        stages: int,
        causal: bool = False,
        hold_gate: bool = False,
    ) -> None:
        super().__init__()
        self.causal = causal
        self.conv_in = nn.Conv1d(latent, width, 3, padding=1)
        self.stacks = nn.ModuleList(
            ResStack(width, depth, growth, reverse=True, causal=causal) for _ in range(stages)
        )
        self.up_convs = nn.ModuleList(nn.Conv1d(width, width, 3, padding=1) for _ in range(stages))
        self.conv_mid = nn.Conv1d(width, width, 3, padding=1)
        self.conv_out = nn.Conv1d(width, d_out, 3, padding=1)
        # the hold gate (robostar_generator.tokenizer.hold_gate): same reach as conv_out
        self.gate_out: nn.Conv1d | None = None
        if hold_gate:
            self.gate_out = nn.Conv1d(width, 1, 3, padding=1)
            nn.init.zeros_(self.gate_out.weight)
            nn.init.constant_(self.gate_out.bias, HOLD_GATE_BIAS)

    @property
    def factor(self) -> int:
        """Frames per token, ``2**stages``."""
        return 2 ** len(self.stacks)

    def proposals(
        self, z: torch.Tensor, mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(B, latent, L) -> proposals (B, d_out, T) and hold gates (B, 1, T) in (0, 1) (None
        without a hold gate); masked."""
        h = F.relu(self.conv_in(z * mask)) * mask  # (B, W, L)
        for stack, conv in zip(self.stacks, self.up_convs, strict=True):
            h = stack(h, mask)
            h = F.interpolate(h, scale_factor=2, mode="nearest")
            mask = mask.repeat_interleave(2, dim=-1)
            h = conv(h) * mask  # (B, W, 2T)
        h = F.relu(self.conv_mid(h)) * mask
        gate = None if self.gate_out is None else torch.sigmoid(self.gate_out(h)) * mask
        return self.conv_out(h) * mask, gate  # (B, d_out, T), (B, 1, T)

    def forward(self, z: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B, latent, L) -> (B, d_out, T) normalised motion (the hold recurrence applied)."""
        proposal, gate = self.proposals(z, mask)
        if gate is None:
            return proposal
        m = mask.repeat_interleave(self.factor, dim=-1)
        held = apply_hold(proposal.transpose(1, 2), gate.transpose(1, 2)).transpose(1, 2)
        return held * m

    def token_reach(self, frame: int) -> tuple[int, int]:
        """Lowest and highest token index output ``frame`` depends on (may lie outside [0, L)).

        Walks the layers backwards: a k=3 conv widens by 1 each side, a residual stack by its
        ``reach`` (past, future), a nearest x2 upsample maps output j to input floor(j / 2).
        """
        lo = hi = frame
        lo, hi = lo - 2, hi + 2  # conv_out, conv_mid
        for stack in reversed(self.stacks):
            lo, hi = lo - 1, hi + 1  # conv after the upsample
            lo, hi = lo // 2, hi // 2  # nearest upsample
            past, future = stack.reach
            lo, hi = lo - past, hi + future
        return lo - 1, hi + 1  # conv_in
