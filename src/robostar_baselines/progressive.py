"""Continuous-regression baseline in the Progressive Transformers family (Saunders et al. 2020).

A text encoder (the generator's language backbone) and a causal transformer decoder regress
z-normalised 133-D frames autoregressively. Every frame carries a *progress counter*
c_t = (t + 1) / T in (0, 1]: the decoder input of step t is the previous frame and its counter
[x_{t-1}; c_{t-1}] (a zero frame and counter 0 at t = 0), projected to the model width; the
output is the next frame and counter. Training is teacher-forced MSE over the 134 values
(frames z-normalised with the training statistics, std floored at 1e-2), optionally with
Gaussian noise on the input frames (the paper's data augmentation against drift). At
inference the predicted frame and counter are fed back until the counter reaches
``stop_counter`` (or ``max_frames``).

Regression to the conditional mean is what makes this family collapse towards slow,
low-amplitude motion; the dynamics metrics (Dynamic Degree, Magnitude Ratio, Freeze-tail)
are there to catch that.
"""

from __future__ import annotations

import random
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from robostar_baselines import checkpoint as ckpt
from robostar_baselines.errors import BaselineConfigError, BaselineInputError
from robostar_core.motion import Motion, layout
from robostar_core.motion.normalize import Normalizer
from robostar_generator.model.backbone import EncodedText, LanguageBackbone, build_backbone
from robostar_generator.model.config import BackboneConfig, GeneratorConfig
from robostar_generator.model.sign_generator import Generation, clean_texts

KIND = "progressive"
STD_FLOOR = 1e-2


@dataclass
class ProgressiveConfig:
    """The continuous regressor.

    Attributes:
        d_model, n_layers, n_heads, d_ff, dropout: the motion decoder.
        max_frames: longest training target / generated sequence [frames].
        stop_counter: generation stops after the first frame whose counter >= this.
        input_noise: std of Gaussian noise added to teacher-forced input frames (z units).
        counter_weight: weight of the counter's squared error relative to one frame dim.
        fps: frame rate [frames/s].
        backbone: the language backbone.
    """

    d_model: int = 256
    n_layers: int = 4
    n_heads: int = 4
    d_ff: int = 1024
    dropout: float = 0.1
    max_frames: int = 400
    stop_counter: float = 0.98
    input_noise: float = 0.0
    counter_weight: float = 1.0
    fps: float = layout.DEFAULT_FPS
    backbone: BackboneConfig = field(default_factory=BackboneConfig)

    def __post_init__(self) -> None:
        if isinstance(self.backbone, dict):
            self.backbone = BackboneConfig(**self.backbone)
        if self.max_frames < 2:
            raise BaselineConfigError(f"max_frames={self.max_frames} must be >= 2")
        if not 0.0 < self.stop_counter <= 1.0:
            raise BaselineConfigError(f"stop_counter={self.stop_counter} outside (0, 1]")
        if self.input_noise < 0 or self.counter_weight < 0:
            raise BaselineConfigError("input_noise and counter_weight must be >= 0")
        self.decoder_config()

    def decoder_config(self) -> GeneratorConfig:
        """Generator config carrying the decoder sizes (builds the same decoder class)."""
        return GeneratorConfig(
            divisors=(1,),
            d_model=self.d_model,
            n_layers=self.n_layers,
            n_heads=self.n_heads,
            d_ff=self.d_ff,
            dropout=self.dropout,
            backbone=self.backbone,
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class ProgressiveNetwork(nn.Module):
    """Backbone + frame/counter input projection + causal decoder + frame/counter head."""

    def __init__(self, config: ProgressiveConfig, backbone: LanguageBackbone) -> None:
        super().__init__()
        self.config = config
        self.backbone = backbone
        D = backbone.decoder_width or config.d_model
        self.decoder = backbone.build_decoder(config.decoder_config())
        self.inp = nn.Linear(layout.DIM + 1, D)
        self.pos_embed = nn.Embedding(config.max_frames, D)
        self.out = nn.Linear(D, layout.DIM + 1)
        nn.init.normal_(self.pos_embed.weight, std=0.02)

    def new_parameters(self) -> list[nn.Parameter]:
        pre = {id(p) for p in self.backbone.pretrained_parameters()}
        return [p for p in self.parameters() if id(p) not in pre]

    def forward(
        self,
        text: EncodedText,
        frames: torch.Tensor,
        lengths: torch.Tensor,
        *,
        generator: torch.Generator | None = None,
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """Teacher-forced MSE.

        Args:
            frames: (B, T, 133) z-normalised frames (padding ignored).
            lengths: (B,) valid frames, each in [1, T].
        """
        B, T, _ = frames.shape
        t = torch.arange(T, device=frames.device)[None]
        valid = t < lengths[:, None]
        counter = ((t + 1).float() / lengths[:, None].float()).clamp(max=1.0)  # (B, T)
        target = torch.cat([frames, counter[..., None]], dim=-1)
        shifted = torch.cat([target.new_zeros(B, 1, layout.DIM + 1), target[:, :-1]], dim=1)
        if self.training and self.config.input_noise > 0:
            noise = torch.randn(shifted[..., :-1].shape, generator=generator).to(frames.device)
            shifted = torch.cat(
                [shifted[..., :-1] + self.config.input_noise * noise, shifted[..., -1:]], -1
            )
        x = self.inp(shifted) + self.pos_embed.weight[:T]
        h, _ = self.decoder(x, text.hidden, text.mask)
        pred = self.out(h)
        err = (pred - target) ** 2
        v = valid[..., None].float()
        frame_mse = (err[..., :-1] * v).sum() / (v.sum() * layout.DIM)
        counter_mse = (err[..., -1:] * v).sum() / v.sum()
        w = self.config.counter_weight
        total = (frame_mse * layout.DIM + w * counter_mse) / (layout.DIM + w)
        logs = {
            "loss": float(total.detach()),
            "frame_mse": float(frame_mse.detach()),
            "counter_mse": float(counter_mse.detach()),
        }
        return total, logs

    @torch.no_grad()
    def decode(self, text: EncodedText, lengths: Sequence[int | None]) -> list[np.ndarray]:
        """Autoregressive regression with the KV cache; per sample a (T_b, 133) z-array."""
        cfg = self.config
        B = len(lengths)
        limit = max(cfg.max_frames if n is None else int(n) for n in lengths)
        x_prev = text.hidden.new_zeros(B, 1, layout.DIM + 1)
        cache = None
        frames: list[torch.Tensor] = []
        ends = [None if n is None else int(n) for n in lengths]
        for t in range(limit):
            x = self.inp(x_prev) + self.pos_embed.weight[t]
            h, cache = self.decoder(x, text.hidden, text.mask, cache, use_cache=True)
            y = self.out(h[:, -1])  # (B, 134)
            frames.append(y[:, :-1])
            for b in range(B):
                if ends[b] is None and float(y[b, -1]) >= cfg.stop_counter:
                    ends[b] = t + 1
            if all(e is not None and e <= t + 1 for e in ends):
                break
            x_prev = y[:, None]
        stacked = torch.stack(frames, dim=1).float().cpu().numpy()  # (B, T, 133)
        return [stacked[b, : (ends[b] or len(frames))] for b in range(B)]


class ProgressiveTransformer:
    """The trainable / saveable continuous baseline with ``generate`` like the generator.

    Args:
        network: the :class:`ProgressiveNetwork`.
        normalizer: the z-normalisation of the training frames (133-D).
    """

    kind = KIND

    def __init__(self, network: ProgressiveNetwork, normalizer: Normalizer) -> None:
        if normalizer.dim != layout.DIM:
            raise BaselineConfigError(f"normalizer has dim {normalizer.dim}, need {layout.DIM}")
        self.network = network
        self.normalizer = normalizer

    @property
    def config(self) -> ProgressiveConfig:
        return self.network.config

    @property
    def device(self) -> torch.device:
        return next(self.network.parameters()).device

    @classmethod
    def build(
        cls, config: ProgressiveConfig, train_motions: Sequence[np.ndarray]
    ) -> ProgressiveTransformer:
        """A fresh model whose normaliser is fitted on the (T_i, 133) training motions."""
        if not train_motions:
            raise BaselineInputError("no training motions to fit the normaliser on")
        fitted = Normalizer.fit([np.asarray(m, dtype=np.float64) for m in train_motions])
        norm = Normalizer(fitted.mean, np.maximum(fitted.std, STD_FLOOR), eps=fitted.eps)
        return cls(ProgressiveNetwork(config, build_backbone(config.backbone)), norm)

    def new_parameters(self) -> list[nn.Parameter]:
        return self.network.new_parameters()

    def pretrained_parameters(self) -> list[nn.Parameter]:
        return self.network.backbone.pretrained_parameters()

    def pad(self, motions: Sequence[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalise and pad raw (T_i, 133) motions (cut to ``max_frames``) -> (B, T, 133), (B,)."""
        cap = self.config.max_frames
        arrs = []
        for i, m in enumerate(motions):
            m = np.asarray(m, dtype=np.float32)
            if m.ndim != 2 or m.shape[1] != layout.DIM or m.shape[0] == 0:
                raise BaselineInputError(f"motion {i} must be (T >= 1, 133), got {m.shape}")
            if not np.all(np.isfinite(m)):
                raise BaselineInputError(f"motion {i} holds NaN or inf values")
            arrs.append(self.normalizer.apply(m[:cap]).astype(np.float32))
        lens = [len(a) for a in arrs]
        out = np.zeros((len(arrs), max(lens), layout.DIM), dtype=np.float32)
        for b, a in enumerate(arrs):
            out[b, : len(a)] = a
        dev = self.device
        return torch.from_numpy(out).to(dev), torch.tensor(lens, device=dev)

    def loss(
        self,
        examples: Sequence[Any],
        rng: random.Random,
        *,
        generator: torch.Generator | None = None,
    ) -> tuple[torch.Tensor, dict]:
        """Training loss of a batch of ``Motion``-like examples (``.text``, ``.data``)."""
        if not examples:
            raise BaselineInputError("empty training batch")
        frames, lengths = self.pad([ex.data for ex in examples])
        net = self.network
        enc = net.backbone.encode([ex.text for ex in examples])
        return net(enc, frames, lengths, generator=generator)

    @torch.no_grad()
    def generate(
        self, texts: Sequence[str], *, lengths: Sequence[int | None] | None = None
    ) -> list[Generation]:
        """Generate motions; ``Generation.scales`` is empty and ``length`` counts *frames*.

        Args:
            lengths: optional frame counts in [1, max_frames]; ``None`` stops by the counter.
        """
        texts = clean_texts(texts)
        if lengths is None:
            lengths = [None] * len(texts)
        if len(lengths) != len(texts):
            raise BaselineInputError(f"{len(lengths)} lengths given for {len(texts)} texts")
        for i, n in enumerate(lengths):
            if n is not None and not 1 <= int(n) <= self.config.max_frames:
                raise BaselineInputError(
                    f"lengths[{i}]={n} outside [1, {self.config.max_frames}] frames"
                )
        net = self.network.eval()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            enc = net.backbone.encode(list(texts))
        z = net.decode(enc, list(lengths))
        out = []
        for b, text in enumerate(texts):
            data = self.normalizer.invert(z[b]).astype(np.float32)
            out.append(
                Generation(
                    text=text,
                    scales=[],
                    divisors=(),
                    motion=Motion(data, fps=self.config.fps, text=text),
                    length=len(data),
                    length_predicted=lengths[b] is None,
                    prompt=text,
                    truncated=enc.truncated[b],
                )
            )
        return out

    # --- persistence --------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        path = Path(path)
        ckpt.write_meta(path, KIND, self.config.to_dict())
        ckpt.save_network(path, self.network, self.network.backbone)
        np.savez(
            path / "normalizer.npz",
            mean=self.normalizer.mean,
            std=self.normalizer.std,
            eps=np.float64(self.normalizer.eps),
        )

    @classmethod
    def load(cls, path: str | Path, device: str | torch.device = "cpu") -> ProgressiveTransformer:
        path = Path(path)
        config = ProgressiveConfig(**ckpt.read_meta(path, KIND)["config"])
        network = ProgressiveNetwork(config, ckpt.load_backbone(path, config.backbone))
        ckpt.load_weights(path, network)
        network.to(device).eval()
        z = np.load(path / "normalizer.npz")
        return cls(network, Normalizer(z["mean"], z["std"], eps=float(z["eps"])))
