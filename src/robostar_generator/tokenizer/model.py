"""Part-wise motion tokenizers (paper sec. 3.1): one conv encoder / quantizer / decoder per part.

Raw (B, T, 133) motion is normalised with the embedded :class:`Normalizer`, split into the
``layout`` part streams (body 43-D incl. face, each hand 45-D), encoded to (B, L, C) latents with
``L = ceil(T / 4)``, projected to the quantizer space (FSQ d_q = 3, or the VQ code dim),
quantized to token ids in ``[0, K_p)`` (0-based; body 96, hands 192), and decoded back.

Variable lengths: a sample of ``n`` frames has ``ceil(n / 4)`` tokens; its last frame is
repeated up to ``4 * ceil(n / 4)`` frames before encoding (so 1-3 frame sequences give one token),
and every conv layer masks the batch padding, so a padded batch gives exactly the per-sample
results. Decoded frames past ``4 * L_b`` are zero.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from robostar_core.motion import layout
from robostar_core.motion.normalize import Normalizer

from .config import TokenizerConfig
from .conv import Decoder, Encoder
from .exceptions import CheckpointError, EmptyBatchError, NonFiniteInputError, ShapeError
from .fsq import FSQ
from .objective import TokenizerObjective
from .vq import EMAVectorQuantizer

__all__ = [
    "CHECKPOINT_FORMAT",
    "MotionTokenizer",
    "PartOutput",
    "PartTokenizer",
    "TokenizerOutput",
    "fit_normalizer",
    "sha256_file",
    "token_lengths",
]

CHECKPOINT_FORMAT = "robostar-motion-tokenizer-v1"
MIN_STD = 1e-2
"""Floor on the per-dimension std used by :func:`fit_normalizer` [rad or unitless]. Dimensions
that (almost) never move in the training data would otherwise turn small deviations at test time
into huge normalised inputs."""


def fit_normalizer(arrays: Sequence[np.ndarray], *, min_std: float = MIN_STD) -> Normalizer:
    """Per-dimension mean/std over all frames of (T_i, 133) arrays, std floored at ``min_std``."""
    fitted = Normalizer.fit(arrays)
    return Normalizer(fitted.mean, np.maximum(fitted.std, min_std), eps=fitted.eps)


def token_lengths(lengths: torch.Tensor, factor: int = 4) -> torch.Tensor:
    """Finest-scale token lengths ``ceil(n / factor)`` of frame lengths ``n``. Shape (B,)."""
    return torch.div(lengths + factor - 1, factor, rounding_mode="floor")


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass
class PartOutput:
    """One part's forward pass (normalised features, channel-last)."""

    recon: torch.Tensor  # (B, 4L, d_p)
    indices: torch.Tensor  # (B, L) long
    commitment: torch.Tensor  # scalar


@dataclass
class TokenizerOutput:
    """Forward pass of all parts, plus what the loss needs."""

    parts: dict[str, PartOutput]
    target: torch.Tensor  # (B, 4L, 133) normalised input
    recon: torch.Tensor  # (B, 4L, 133) normalised reconstruction
    loss_mask: torch.Tensor  # (B, 4L) bool, True on the original (unrepeated) frames
    token_lengths: torch.Tensor  # (B,)


class PartTokenizer(nn.Module):
    """Encoder E_p, input projection P_in, quantizer, output projection, decoder of one part.

    Args:
        d_part: feature dimension of the part stream (43 or 45).
        levels: FSQ levels; the VQ variant uses prod(levels) codes (matched vocabulary).
        config: the shared architecture configuration.
    """

    def __init__(self, d_part: int, levels: tuple[int, ...], config: TokenizerConfig) -> None:
        super().__init__()
        c = config
        kw = {"depth": c.depth, "growth": c.dilation_growth, "stages": c.down_stages}
        self.encoder = Encoder(d_part, c.width, c.latent_dim, **kw)
        if c.quantizer == "fsq":
            self.quantizer: FSQ | EMAVectorQuantizer = FSQ(levels)
            q_dim = self.quantizer.dim
        else:
            K = math.prod(levels)  # matched vocabulary size
            self.quantizer = EMAVectorQuantizer(
                K, c.vq_dim, decay=c.vq_decay, restart_dead=c.vq_restart_dead
            )
            q_dim = c.vq_dim
        self.proj_in = nn.Linear(c.latent_dim, q_dim)  # P_in
        self.proj_out = nn.Linear(q_dim, c.latent_dim)
        self.decoder = Decoder(
            d_part, c.width, c.latent_dim, **kw, causal=c.causal_decoder, hold_gate=c.hold_gate
        )

    @property
    def codebook_size(self) -> int:
        return self.quantizer.codebook_size

    def forward(self, x: torch.Tensor, frame_mask: torch.Tensor) -> PartOutput:
        """x: (B, 4L, d_p) normalised, frame_mask: (B, 4L) bool -> reconstruction and tokens."""
        token_mask = frame_mask[:, :: self.decoder.factor]  # (B, L)
        u = self.latent(x, frame_mask)  # (B, L, d_q)
        u_hat, indices = self.quantizer.quantize(u)
        if self.training and isinstance(self.quantizer, EMAVectorQuantizer):
            self.quantizer.ema_update(u, indices, token_mask)
        commitment = self.quantizer.commitment_loss(u, u_hat, token_mask)
        recon = self.decode_codes(u_hat, token_mask)
        return PartOutput(recon=recon, indices=indices, commitment=commitment)

    def latent(self, x: torch.Tensor, frame_mask: torch.Tensor) -> torch.Tensor:
        """(B, 4L, d_p) -> (B, L, d_q) unquantized latents u = P_in(E_p(x))."""
        m = frame_mask[:, None, :].to(x.dtype)  # (B, 1, 4L)
        h = self.encoder(x.transpose(1, 2), m)  # (B, C, L)
        return self.proj_in(h.transpose(1, 2))

    def decode_codes(self, codes: torch.Tensor, token_mask: torch.Tensor) -> torch.Tensor:
        """(B, L, d_q) code vectors -> (B, 4L, d_p) normalised motion."""
        return self.decoder(*self._decoder_input(codes, token_mask)).transpose(1, 2)

    def decode(self, indices: torch.Tensor, token_mask: torch.Tensor) -> torch.Tensor:
        """(B, L) ids in [0, K) -> (B, 4L, d_p) normalised motion (raises TokenIndexError)."""
        return self.decode_codes(self._codes(indices, token_mask), token_mask)

    def decode_proposals(
        self, indices: torch.Tensor, token_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(B, L) ids -> the decoder's proposals (B, 4L, d_p) (normalised) and hold gates
        (B, 4L, 1), before the hold recurrence (gates None without a hold gate)."""
        h, m = self._decoder_input(self._codes(indices, token_mask), token_mask)
        proposal, gate = self.decoder.proposals(h, m)
        return proposal.transpose(1, 2), None if gate is None else gate.transpose(1, 2)

    def _decoder_input(
        self, codes: torch.Tensor, token_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, L, d_q) codes -> the decoder's input (B, C, L) and mask (B, 1, L)."""
        m = token_mask[:, None, :].to(codes.dtype)
        return self.proj_out(codes).transpose(1, 2), m

    def _codes(self, indices: torch.Tensor, token_mask: torch.Tensor) -> torch.Tensor:
        safe = torch.where(token_mask, indices, torch.zeros_like(indices))
        return self.quantizer.indices_to_codes(safe).to(self.proj_out.weight.dtype)


class MotionTokenizer(nn.Module):
    """Three part tokenizers plus the normalisation statistics.

    Args:
        config: architecture / quantizer configuration.
        normalizer: per-dimension statistics of the training data (133-D); ``None`` = identity.
        objective: loss weights of :meth:`loss` (default: the paper's).
    """

    def __init__(
        self,
        config: TokenizerConfig,
        normalizer: Normalizer | None = None,
        objective: TokenizerObjective | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        self.objective = objective or TokenizerObjective()
        if normalizer is None:
            normalizer = Normalizer(np.zeros(layout.DIM), np.ones(layout.DIM), eps=1e-6)
        if normalizer.dim != layout.DIM:
            raise ShapeError(f"normalizer has dim {normalizer.dim}, expected {layout.DIM}")
        self.normalizer = normalizer
        self.register_buffer("norm_mean", torch.as_tensor(normalizer.mean, dtype=torch.float32))
        scale = torch.as_tensor(normalizer.std + normalizer.eps, dtype=torch.float32)
        self.register_buffer("norm_scale", scale)
        levels = {"body": config.body_levels}
        levels |= {p: config.hand_levels for p in ("left_hand", "right_hand")}
        self.parts = nn.ModuleDict(
            {p: PartTokenizer(layout.PART_DIMS[p], levels[p], config) for p in layout.PARTS}
        )
        for p in layout.PARTS:
            self.register_buffer(
                f"ix_{p}", torch.as_tensor(layout.PART_INDICES[p]), persistent=False
            )

    def extra_repr(self) -> str:
        sizes = ", ".join(f"{p}={k}" for p, k in self.vocab_sizes.items())
        return f"quantizer={self.config.quantizer}, factor={self.factor}, vocab=({sizes})"

    # --- properties ---------------------------------------------------------------------------
    @property
    def factor(self) -> int:
        """Frames per finest token (4)."""
        return self.config.factor

    @property
    def vocab_sizes(self) -> dict[str, int]:
        """``{part: K_p}``: 96 for the body, 192 per hand with the paper levels."""
        return {p: m.codebook_size for p, m in self.parts.items()}

    @property
    def quantizers(self) -> dict[str, FSQ | EMAVectorQuantizer]:
        """``{part: quantizer}`` for :func:`~robostar_generator.tokenizer.pyramid.build_pyramid`."""
        return {p: m.quantizer for p, m in self.parts.items()}

    @property
    def device(self) -> torch.device:
        return self.norm_mean.device

    def _index(self, part: str) -> torch.Tensor:
        return getattr(self, f"ix_{part}")

    # --- input preparation --------------------------------------------------------------------
    def prepare(
        self, data: torch.Tensor | np.ndarray, lengths: torch.Tensor | Sequence[int] | None = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """Validate, pad and normalise a raw batch.

        Args:
            data: (B, T, 133) raw motion [rad]; values past a sample's length are ignored.
            lengths: valid frames per sample (B,), each in [1, T]; default T for all.

        Returns:
            ``(x, frame_mask, loss_mask, token_lengths)``: x (B, 4L, 133) normalised, with each
            sample's last frame repeated up to 4 L_b frames; frame_mask (B, 4L) True up to
            4 L_b; loss_mask (B, 4L) True up to the original length; token lengths L_b (B,).

        Raises:
            ShapeError, EmptyBatchError, NonFiniteInputError.
        """
        x = torch.as_tensor(data, dtype=torch.float32, device=self.device)
        if x.ndim != 3 or x.shape[-1] != layout.DIM:
            raise ShapeError(
                f"motion batch must have shape (B, T, {layout.DIM}), got {tuple(x.shape)}"
            )
        B, T, _ = x.shape
        if B == 0 or T == 0:
            raise EmptyBatchError(f"empty motion batch of shape {tuple(x.shape)}")
        n = torch.full((B,), T, dtype=torch.long) if lengths is None else torch.as_tensor(lengths)
        n = n.to(device=self.device, dtype=torch.long).reshape(-1)
        if n.shape[0] != B:
            raise ShapeError(f"lengths has {n.shape[0]} entries for a batch of {B}")
        if (n > T).any():
            raise ShapeError(f"length {int(n.max())} exceeds the padded length T={T}")
        if (n < 1).any():
            raise EmptyBatchError(
                f"sequence lengths must be >= 1, got {int(n.min())} (all-padding sample)"
            )
        t = torch.arange(T, device=self.device)
        valid = t[None, :] < n[:, None]  # (B, T)
        if not torch.isfinite(x[valid]).all():
            b = int(torch.nonzero(~torch.isfinite(x).all(-1) & valid)[0, 0])
            raise NonFiniteInputError(f"motion sample {b} has NaN or inf at a valid frame")
        L = token_lengths(n, self.factor)  # (B,)
        W = int(L.max()) * self.factor
        tw = torch.arange(W, device=self.device)
        src = torch.minimum(tw[None, :], (n - 1)[:, None])  # repeat the last frame
        x = torch.gather(x, 1, src[..., None].expand(B, W, layout.DIM))
        frame_mask = tw[None, :] < (L * self.factor)[:, None]
        loss_mask = tw[None, :] < n[:, None]
        x = (x - self.norm_mean) / self.norm_scale * frame_mask[..., None]
        return x, frame_mask, loss_mask, L

    # --- training forward ---------------------------------------------------------------------
    def forward(
        self, data: torch.Tensor | np.ndarray, lengths: torch.Tensor | Sequence[int] | None = None
    ) -> TokenizerOutput:
        """Encode, quantize and decode a raw batch (B, T, 133); see :meth:`loss`."""
        x, frame_mask, loss_mask, L = self.prepare(data, lengths)
        outs: dict[str, PartOutput] = {}
        recon = torch.zeros_like(x)
        for p, part in self.parts.items():
            ix = self._index(p)
            outs[p] = part(x[..., ix], frame_mask)
            recon[..., ix] = outs[p].recon.to(recon.dtype)
        return TokenizerOutput(outs, x, recon, loss_mask, L)

    def loss(self, out: TokenizerOutput) -> tuple[torch.Tensor, dict[str, float]]:
        """Sum over parts of masked Smooth-L1 (normalised features) + w * commitment.

        With ``objective.velocity_weight > 0`` a masked Smooth-L1 (``objective.velocity_loss``
        ``"smooth_l1"``) or L1 (``"l1"``) on the frame-to-frame differences of the normalised
        features is added per part (pairs of valid frames). With ``objective.hold_weight > 0``
        :meth:`_hold_penalty` is added per part, with ``objective.speed_weight > 0``
        :meth:`_speed_loss`.
        Returns the total (scalar tensor) and a dict of float logs (per part and totals).
        """
        m = out.loss_mask[..., None].to(out.recon.dtype)  # (B, 4L, 1)
        m_vel = m[:, 1:] * m[:, :-1]  # (B, 4L - 1, 1) both frames valid
        total = out.recon.new_zeros(())
        logs: dict[str, float] = {}
        w_vel = self.objective.velocity_weight
        for p, po in out.parts.items():
            ix = self._index(p)
            rec_p, tgt_p = out.recon[..., ix], out.target[..., ix]
            err = F.smooth_l1_loss(rec_p, tgt_p, reduction="none")
            rec = (err * m).sum() / (m.sum() * len(ix)).clamp_min(1.0)
            total = total + rec + self.objective.commitment_weight * po.commitment
            if w_vel > 0:
                vel_loss = F.l1_loss if self.objective.velocity_loss == "l1" else F.smooth_l1_loss
                verr = vel_loss(rec_p.diff(dim=1), tgt_p.diff(dim=1), reduction="none")
                vel = (verr * m_vel).sum() / (m_vel.sum() * len(ix)).clamp_min(1.0)
                total = total + w_vel * vel
                logs[f"vel_{p}"] = float(vel.detach())
            if self.objective.speed_weight > 0:
                speed = self._speed_loss(rec_p, tgt_p, m_vel)
                total = total + self.objective.speed_weight * speed
                logs[f"speed_{p}"] = float(speed.detach())
            if self.objective.hold_weight > 0:
                hold = self._hold_penalty(rec_p, tgt_p, m_vel)
                total = total + self.objective.hold_weight * hold
                logs[f"hold_{p}"] = float(hold.detach())
            logs[f"rec_{p}"] = float(rec.detach())
            logs[f"commit_{p}"] = float(po.commitment.detach())
        logs["loss"] = float(total.detach())
        return total, logs

    @staticmethod
    def _speed_loss(rec: torch.Tensor, target: torch.Tensor, m_vel: torch.Tensor) -> torch.Tensor:
        """Mean |speed(rec) - speed(target)| over valid frame pairs; speed = the norm of the
        part's frame difference / sqrt(d_p) [normalised units per frame]."""
        d = rec.shape[-1] ** 0.5
        speed = lambda x: x.diff(dim=1).norm(dim=-1, keepdim=True) / d  # noqa: E731
        err = (speed(rec) - speed(target)).abs() * m_vel
        return err.sum() / m_vel.sum().clamp_min(1.0)

    def _hold_penalty(
        self, rec: torch.Tensor, target: torch.Tensor, m_vel: torch.Tensor
    ) -> torch.Tensor:
        """Mean |frame difference| of ``rec`` over the frames where ``target`` holds still.

        rec, target: (B, 4L, d_p) normalised; m_vel: (B, 4L - 1, 1) valid frame pairs. A pair
        is still when the target's RMS frame difference over the part's dimensions is below
        ``objective.hold_threshold`` [normalised units]. L1, so a small jitter costs in proportion
        to its size (under Smooth-L1 it would cost its square).
        """
        d_tgt = target.diff(dim=1)
        still = (d_tgt.pow(2).mean(-1, keepdim=True).sqrt() < self.objective.hold_threshold).to(
            rec.dtype
        ) * m_vel
        jitter = rec.diff(dim=1).abs() * still
        return jitter.sum() / (still.sum() * rec.shape[-1]).clamp_min(1.0)

    # --- inference ----------------------------------------------------------------------------
    @torch.no_grad()
    def encode(
        self, data: torch.Tensor | np.ndarray, lengths: torch.Tensor | Sequence[int] | None = None
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """Raw motion (B, T, 133) -> finest tokens ``{part: LongTensor (B, L)}`` and lengths (B,).

        ``L = ceil(max_b n_b / 4)``; token ids are 0-based in [0, K_p); positions past a
        sample's token length hold 0 (use the returned lengths to mask them).
        """
        x, frame_mask, _, L = self.prepare(data, lengths)
        token_mask = frame_mask[:, :: self.factor]
        tokens = {}
        for p, part in self.parts.items():
            _, ids = part.quantizer.quantize(part.latent(x[..., self._index(p)], frame_mask))
            tokens[p] = torch.where(token_mask, ids, torch.zeros_like(ids))
        return tokens, L

    def decode(
        self,
        tokens: Mapping[str, torch.Tensor | np.ndarray],
        lengths: torch.Tensor | Sequence[int] | None = None,
    ) -> torch.Tensor:
        """Finest tokens ``{part: (B, L)}`` -> raw motion (B, 4L, 133) [rad], zero past 4 L_b.

        Args:
            tokens: ids in [0, K_p) per part, all of shape (B, L); ids past a sample's length
                are ignored.
            lengths: token lengths (B,), each in [1, L]; default L for all.

        Raises:
            TokenIndexError: an id at a valid position is outside [0, K_p).
            ShapeError / EmptyBatchError: inconsistent or empty tokens.
        """
        with torch.no_grad():
            z, frame_mask, _ = self._decode(tokens, lengths)
            return (z * self.norm_scale + self.norm_mean) * frame_mask[..., None]

    @property
    def hold_gated(self) -> bool:
        """Whether the decoders end in the hold recurrence (:mod:`.hold_gate`)."""
        return bool(self.config.hold_gate)

    def decode_proposals(
        self,
        tokens: Mapping[str, torch.Tensor | np.ndarray],
        lengths: torch.Tensor | Sequence[int] | None = None,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """As :meth:`decode`, but before the hold recurrence: raw proposals (B, 4L, 133) [rad]
        and the hold gates ``{part: (B, 4L, 1)}`` (empty without a hold gate, when the
        proposals are the motion). A streaming decoder runs the recurrence itself, from the
        last frame it emitted."""
        with torch.no_grad():
            z, frame_mask, gates = self._decode(tokens, lengths, proposals=True)
            raw = (z * self.norm_scale + self.norm_mean) * frame_mask[..., None]
            return raw, gates

    def _decode(
        self,
        tokens: Mapping[str, torch.Tensor | np.ndarray],
        lengths: torch.Tensor | Sequence[int] | None,
        *,
        proposals: bool = False,
    ) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        missing = [p for p in layout.PARTS if p not in tokens]
        if missing:
            raise ShapeError(f"tokens lack parts {missing}; expected {list(layout.PARTS)}")
        ids = {p: torch.as_tensor(tokens[p], device=self.device) for p in layout.PARTS}
        shapes = {p: tuple(t.shape) for p, t in ids.items()}
        B_L = shapes["body"]
        if len(B_L) != 2 or any(s != B_L for s in shapes.values()):
            raise ShapeError(f"part tokens must share one (B, L) shape, got {shapes}")
        B, L = B_L
        if B == 0 or L == 0:
            raise EmptyBatchError(f"empty token batch of shape {B_L}")
        n = torch.full((B,), L, dtype=torch.long) if lengths is None else torch.as_tensor(lengths)
        n = n.to(device=self.device, dtype=torch.long).reshape(-1)
        if n.shape[0] != B or (n < 1).any() or (n > L).any():
            raise ShapeError(f"token lengths {n.tolist()} must be B={B} values in [1, {L}]")
        token_mask = torch.arange(L, device=self.device)[None, :] < n[:, None]
        out = torch.zeros(B, L * self.factor, layout.DIM, device=self.device)
        gates: dict[str, torch.Tensor] = {}
        for p, part in self.parts.items():
            if proposals:
                z, g = part.decode_proposals(ids[p].long(), token_mask)
                if g is not None:
                    gates[p] = g.float()
            else:
                z = part.decode(ids[p].long(), token_mask)
            out[..., self._index(p)] = z.float()
        return out, token_mask.repeat_interleave(self.factor, dim=1), gates

    # --- persistence --------------------------------------------------------------------------
    def save(self, path: str | Path, *, extra: Mapping[str, object] | None = None) -> str:
        """Write config, weights and normalisation statistics to ``path``; returns its sha256."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        payload = {
            "format": CHECKPOINT_FORMAT,
            "config": self.config.to_dict(),
            "objective": self.objective.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in self.state_dict().items()},
            "normalizer": {
                "mean": torch.as_tensor(self.normalizer.mean),
                "std": torch.as_tensor(self.normalizer.std),
                "eps": float(self.normalizer.eps),
            },
            "extra": dict(extra or {}),
        }
        tmp = path.with_suffix(path.suffix + ".tmp")
        torch.save(payload, tmp)
        tmp.replace(path)
        return sha256_file(path)

    @classmethod
    def load(cls, path: str | Path, *, device: str | torch.device = "cpu") -> MotionTokenizer:
        """Read a checkpoint written by :meth:`save` (or a training checkpoint holding one)."""
        payload = read_checkpoint(path)
        model = cls.from_payload(payload)
        return model.to(device).eval()

    @classmethod
    def from_payload(cls, payload: Mapping[str, object]) -> MotionTokenizer:
        try:
            raw = dict(payload["config"])  # type: ignore[arg-type]
            # checkpoints written before the split keep the loss weights in "config"
            legacy = {k: raw.pop(k) for k in TokenizerObjective.field_names() if k in raw}
            config = TokenizerConfig.from_dict(raw)
            objective = TokenizerObjective(**{**legacy, **dict(payload.get("objective", {}))})  # type: ignore[arg-type]
            nz = payload["normalizer"]
            normalizer = Normalizer(nz["mean"].numpy(), nz["std"].numpy(), eps=nz["eps"])  # type: ignore[index]
            model = cls(config, normalizer, objective)
            model.load_state_dict(payload["state_dict"])  # type: ignore[arg-type]
        except (KeyError, TypeError, RuntimeError, ValueError) as exc:
            raise CheckpointError(f"tokenizer checkpoint is inconsistent: {exc}") from None
        return model


def read_checkpoint(path: str | Path) -> dict:
    """Load a tokenizer checkpoint dict, checking its format tag (raises CheckpointError)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"tokenizer checkpoint {path} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for corrupt files
        raise CheckpointError(f"cannot read tokenizer checkpoint {path}: {exc}") from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        fmt = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"{path} is not a {CHECKPOINT_FORMAT} checkpoint (format {fmt!r})")
    return payload
