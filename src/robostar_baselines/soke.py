"""SOKE-style flat autoregressive baseline over part-wise tokens (Zuo et al., "Signs as Tokens").

One decoder step emits the three part tokens of one finest-scale position (multi-head
decoding). The input of step tau is

    x_tau = [BOS if tau == 0 else sum_p w_p Emb_p(z_{tau-1}^(p))] + pos_tau,   w = (0.2, 0.4, 0.4)

(body, left hand, right hand: SOKE's weighted part embeddings). Causal self-attention runs over
the whole sequence, text enters by cross-attention to the language backbone's encoding of the
prompt, and the prompt carries the retrieved dictionary signs' codes (SOKE's retrieval
enhancement, the same :class:`~robostar_generator.model.SignRetriever` as the generator).
There is no temporal pyramid, no cross-scale context, no SC / GCC and no length head.

Length: as in SOKE, by an end token. Every part vocabulary gets one extra id ``K_p`` (EOS)
that is the target after the last real position; greedy decoding stops a sentence at the first
step where at least two of the three heads pick EOS (a head that picks EOS while the others
continue emits its best real code instead). EOS is never allowed at step 0, and a sentence that
never ends stops at ``max_tokens``. A caller-given length forces exactly that many steps.

The backbone, motion decoder, tokenizer and retriever are the generator's own classes; the
tokens are those of a part-wise VQ-VAE tokenizer in SOKE (``TokenizerConfig(quantizer="vq")``)
but any :class:`~robostar_generator.tokenizer.MotionTokenizer` works.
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
import torch.nn.functional as F
from torch import nn

from robostar_baselines import checkpoint as ckpt
from robostar_baselines.errors import BaselineConfigError, BaselineInputError
from robostar_core.motion import Motion, layout
from robostar_generator.model.backbone import EncodedText, LanguageBackbone, build_backbone
from robostar_generator.model.config import PARTS, BackboneConfig, GeneratorConfig
from robostar_generator.model.retrieval import SignRetriever
from robostar_generator.model.sign_generator import Generation, clean_texts

KIND = "soke"


@dataclass
class SOKEConfig:
    """The flat AR baseline.

    Attributes:
        vocab_sizes: real codes per part (the tokenizer's K_p; EOS is the extra id K_p).
        d_model, n_layers, n_heads, d_ff, dropout: the motion decoder (ignored for HF decoders).
        max_tokens: longest decoded sequence [finest tokens] (targets are cut to it).
        part_input_weights: w_p of the input embedding mix (SOKE: 0.2, 0.4, 0.4).
        part_loss_weights: CE weight per part (SOKE: equal).
        retrieval, retrieval_dropout: cues in the prompt; per-sample training drop probability.
        fps: frame rate of the decoded motion [frames/s].
        backbone: the language backbone (see :class:`BackboneConfig`).
    """

    vocab_sizes: dict[str, int] = field(default_factory=layout.codebook_sizes)
    d_model: int = 256
    n_layers: int = 4
    n_heads: int = 4
    d_ff: int = 1024
    dropout: float = 0.1
    max_tokens: int = 100
    part_input_weights: tuple[float, float, float] = (0.2, 0.4, 0.4)
    part_loss_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    retrieval: bool = True
    retrieval_dropout: float = 0.10
    fps: float = layout.DEFAULT_FPS
    backbone: BackboneConfig = field(default_factory=BackboneConfig)

    def __post_init__(self) -> None:
        if isinstance(self.backbone, dict):
            self.backbone = BackboneConfig(**self.backbone)
        self.part_input_weights = tuple(float(w) for w in self.part_input_weights)
        self.part_loss_weights = tuple(float(w) for w in self.part_loss_weights)
        if sorted(self.vocab_sizes) != sorted(PARTS) or min(self.vocab_sizes.values()) < 2:
            raise BaselineConfigError(f"vocab_sizes={self.vocab_sizes} must give >= 2 per part")
        if len(self.part_input_weights) != 3 or len(self.part_loss_weights) != 3:
            raise BaselineConfigError("part_input_weights / part_loss_weights need 3 values")
        if not 1 <= self.max_tokens <= 10000:
            raise BaselineConfigError(f"max_tokens={self.max_tokens} outside [1, 10000]")
        if not 0.0 <= self.retrieval_dropout <= 1.0:
            raise BaselineConfigError(f"retrieval_dropout={self.retrieval_dropout} not in [0,1]")
        self.decoder_config()  # validates the decoder sizes

    def decoder_config(self) -> GeneratorConfig:
        """The generator config whose decoder fields build the same motion decoder."""
        return GeneratorConfig(
            divisors=(1,),
            vocab_sizes=dict(self.vocab_sizes),
            d_model=self.d_model,
            n_layers=self.n_layers,
            n_heads=self.n_heads,
            d_ff=self.d_ff,
            dropout=self.dropout,
            max_tokens=self.max_tokens,
            backbone=self.backbone,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable (round trip ``SOKEConfig(**d)``)."""
        return asdict(self)


class SOKENetwork(nn.Module):
    """Backbone + causal motion decoder + part embeddings and heads (with EOS)."""

    def __init__(self, config: SOKEConfig, backbone: LanguageBackbone) -> None:
        super().__init__()
        self.config = config
        self.backbone = backbone
        D = backbone.decoder_width or config.d_model
        self.decoder = backbone.build_decoder(config.decoder_config())
        self.eos = {p: config.vocab_sizes[p] for p in PARTS}
        self.token_embed = nn.ModuleDict(
            {p: nn.Embedding(config.vocab_sizes[p] + 1, D) for p in PARTS}
        )
        self.bos = nn.Parameter(torch.randn(D) * 0.02)
        self.pos_embed = nn.Embedding(config.max_tokens + 1, D)
        self.heads = nn.ModuleDict({p: nn.Linear(D, config.vocab_sizes[p] + 1) for p in PARTS})
        for emb in [*self.token_embed.values(), self.pos_embed]:
            nn.init.normal_(emb.weight, std=0.02)

    def new_parameters(self) -> list[nn.Parameter]:
        """Parameters not from a pretrained checkpoint."""
        pre = {id(p) for p in self.backbone.pretrained_parameters()}
        return [p for p in self.parameters() if id(p) not in pre]

    def mix(self, tokens: dict[str, torch.Tensor]) -> torch.Tensor:
        """sum_p w_p Emb_p(z^(p)): {part: (B, L)} -> (B, L, D)."""
        w = self.config.part_input_weights
        return sum(wp * self.token_embed[p](tokens[p]) for wp, p in zip(w, PARTS, strict=True))

    def forward(
        self, text: EncodedText, tokens: dict[str, torch.Tensor], lengths: torch.Tensor
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """Teacher-forced CE with EOS targets.

        Args:
            text: encoded prompts (B, S, H).
            tokens: finest tokens {part: (B, L_pad)} long (padding may hold any real id).
            lengths: (B,) valid lengths in [1, min(L_pad, max_tokens)].

        Returns:
            The weighted mean part CE (scalar) and float logs (CE and accuracy per part).
        """
        B = lengths.shape[0]
        width = int(lengths.max()) + 1  # one extra step for EOS
        pos = torch.arange(width, device=lengths.device)[None]
        valid = pos <= lengths[:, None]  # (B, width): real positions + the EOS step
        target, prev = {}, {}
        for p in PARTS:
            t = tokens[p][:, : width - 1]
            full = torch.cat([t, t.new_zeros(B, 1)], dim=1)
            target[p] = torch.where(pos == lengths[:, None], self.eos[p], full)
            prev[p] = full[:, : width - 1]
        x = torch.cat([self.bos.expand(B, 1, -1), self.mix(prev)], dim=1)
        x = x + self.pos_embed.weight[:width]
        h, _ = self.decoder(x, text.hidden, text.mask)
        total = h.new_zeros(())
        logs: dict[str, float] = {}
        w = self.config.part_loss_weights
        for wp, p in zip(w, PARTS, strict=True):
            logits = self.heads[p](h)
            ce = F.cross_entropy(logits[valid].float(), target[p][valid])
            total = total + wp * ce
            logs[f"ce_{p}"] = float(ce.detach())
            logs[f"acc_{p}"] = float((logits[valid].argmax(-1) == target[p][valid]).float().mean())
        total = total / sum(w)
        logs["loss"] = float(total.detach())
        return total, logs

    @torch.no_grad()
    def decode(
        self, text: EncodedText, lengths: Sequence[int | None]
    ) -> list[dict[str, np.ndarray]]:
        """Greedy decoding with the KV cache; per sample {part: (L_b,)} real codes.

        ``lengths[b]`` forces exactly that many steps (EOS masked); ``None`` stops at EOS
        (majority of heads) or at ``max_tokens``.
        """
        cfg = self.config
        B = len(lengths)
        forced = [None if n is None else int(n) for n in lengths]
        limit = max(n if n is not None else cfg.max_tokens for n in forced)
        done = [False] * B
        out: list[dict[str, list[int]]] = [{p: [] for p in PARTS} for _ in range(B)]
        cache, prev = None, None
        for t in range(limit):
            if prev is None:
                x = self.bos.expand(B, 1, -1)
            else:
                x = self.mix({p: v[:, None] for p, v in prev.items()})
            x = x + self.pos_embed.weight[t]
            h, cache = self.decoder(x, text.hidden, text.mask, cache, use_cache=True)
            logits = {p: self.heads[p](h[:, -1]).float() for p in PARTS}
            eos_vote = sum((logits[p].argmax(-1) == self.eos[p]).long() for p in PARTS)
            prev = {}
            for p in PARTS:
                real = logits[p].clone()
                real[:, self.eos[p]] = -torch.inf
                prev[p] = real.argmax(-1)
            for b in range(B):
                if done[b]:
                    continue
                n = forced[b]
                stop = (n is None and t > 0 and int(eos_vote[b]) >= 2) or (n is not None and t >= n)
                if stop:
                    done[b] = True
                    continue
                for p in PARTS:
                    out[b][p].append(int(prev[p][b]))
            if all(done):
                break
        return [{p: np.asarray(o[p], dtype=np.int64) for p in PARTS} for o in out]


class SOKEGenerator:
    """Network + motion tokenizer + retriever; ``generate`` like the next-scale generator.

    Args:
        network: the :class:`SOKENetwork`.
        tokenizer: a part-wise :class:`~robostar_generator.tokenizer.MotionTokenizer`.
        retriever: the :class:`SignRetriever` (``None``: no cues).
    """

    kind = KIND

    def __init__(self, network: SOKENetwork, tokenizer: Any, retriever: SignRetriever | None):
        self.network = network
        self.tokenizer = tokenizer
        self.retriever = retriever

    @property
    def config(self) -> SOKEConfig:
        return self.network.config

    @property
    def device(self) -> torch.device:
        return next(self.network.parameters()).device

    @classmethod
    def build(
        cls, config: SOKEConfig, tokenizer: Any, retriever: SignRetriever | None = None
    ) -> SOKEGenerator:
        """A freshly initialised baseline; ``vocab_sizes`` must match the tokenizer's."""
        if dict(tokenizer.vocab_sizes) != dict(config.vocab_sizes):
            raise BaselineConfigError(
                f"config vocab_sizes {config.vocab_sizes} != tokenizer {tokenizer.vocab_sizes}"
            )
        return cls(SOKENetwork(config, build_backbone(config.backbone)), tokenizer, retriever)

    # --- prompts and training -----------------------------------------------------------
    def prompt(self, text: str) -> tuple[str, list[str]]:
        """The conditioning prompt and the matched words (no cues if retrieval is off)."""
        if not (self.config.retrieval and self.retriever is not None):
            return text, []
        signs = self.retriever.retrieve(text)
        return text + self.retriever.serialise(signs), [s.word for s in signs]

    def new_parameters(self) -> list[nn.Parameter]:
        return self.network.new_parameters()

    def pretrained_parameters(self) -> list[nn.Parameter]:
        return self.network.backbone.pretrained_parameters()

    def loss(self, examples: Sequence[Any], rng: random.Random) -> tuple[torch.Tensor, dict]:
        """Training loss of a batch of tokenised examples (``.text``, ``.scales[-1]``).

        Retrieval cues are dropped per sample with ``retrieval_dropout``.
        """
        if not examples:
            raise BaselineInputError("empty training batch")
        cfg = self.config
        prompts = []
        for ex in examples:
            drop = cfg.retrieval_dropout > 0 and rng.random() < cfg.retrieval_dropout
            prompts.append(ex.text if drop else self.prompt(ex.text)[0])
        tokens, lengths = self.pad([ex.scales[-1] for ex in examples])
        net = self.network
        return net(net.backbone.encode(prompts), tokens, lengths)

    def pad(
        self, finest: Sequence[dict[str, np.ndarray]]
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """Pad {part: (L_b,)} codes (cut to ``max_tokens``) to {part: (B, L)} and lengths (B,)."""
        cap = self.config.max_tokens
        lens = [min(len(f["body"]), cap) for f in finest]
        if min(lens) < 1:
            raise BaselineInputError("a training example has no tokens")
        width = max(lens)
        out = {p: torch.zeros(len(finest), width, dtype=torch.long) for p in PARTS}
        for b, f in enumerate(finest):
            for p in PARTS:
                v = np.asarray(f[p])[: lens[b]]
                if v.size and (v.min() < 0 or v.max() >= self.config.vocab_sizes[p]):
                    raise BaselineInputError(
                        f"example {b} part {p!r} has ids outside [0, {self.config.vocab_sizes[p]})"
                    )
                out[p][b, : lens[b]] = torch.from_numpy(v)
        dev = self.device
        return {p: t.to(dev) for p, t in out.items()}, torch.tensor(lens, device=dev)

    # --- generation ---------------------------------------------------------------------
    @torch.no_grad()
    def generate(
        self, texts: Sequence[str], *, lengths: Sequence[int | None] | None = None
    ) -> list[Generation]:
        """Greedy generation; ``Generation.scales`` holds the one (finest) scale.

        Args:
            texts: sentences (empty entries raise ``EmptyTextError``).
            lengths: optional finest-scale lengths per sentence, each in [1, max_tokens];
                ``None`` entries end at the EOS token.
        """
        texts = clean_texts(texts)
        if lengths is None:
            lengths = [None] * len(texts)
        if len(lengths) != len(texts):
            raise BaselineInputError(f"{len(lengths)} lengths given for {len(texts)} texts")
        for i, n in enumerate(lengths):
            if n is not None and not 1 <= int(n) <= self.config.max_tokens:
                raise BaselineInputError(
                    f"lengths[{i}]={n} outside [1, {self.config.max_tokens}] finest tokens"
                )
        prompts, words = zip(*(self.prompt(t) for t in texts), strict=True)
        net = self.network.eval()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            enc = net.backbone.encode(list(prompts))
        codes = net.decode(enc, list(lengths))
        out = []
        for b, text in enumerate(texts):
            c = codes[b]
            if len(c["body"]) == 0:  # only possible for max_tokens decoding cut at 0
                c = {p: np.zeros(1, dtype=np.int64) for p in PARTS}
            out.append(
                Generation(
                    text=text,
                    scales=[c],
                    divisors=(1,),
                    motion=self.decode_motion(c, text=text),
                    length=len(c["body"]),
                    length_predicted=lengths[b] is None,
                    prompt=prompts[b],
                    retrieved=list(words[b]),
                    truncated=enc.truncated[b],
                )
            )
        return out

    def decode_motion(self, finest: dict[str, np.ndarray], *, text: str = "") -> Motion:
        """Decode {part: (L,)} codes to a :class:`Motion` of 4L frames."""
        dev = getattr(self.tokenizer, "device", "cpu")
        tok = {p: torch.as_tensor(finest[p], dtype=torch.long, device=dev)[None] for p in PARTS}
        data = self.tokenizer.decode(tok).detach().cpu().numpy()
        return Motion(data[0].astype(np.float32), fps=self.config.fps, text=text)

    # --- persistence --------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write a self-contained checkpoint directory."""
        path = Path(path)
        ckpt.write_meta(path, KIND, self.config.to_dict())
        ckpt.save_network(path, self.network, self.network.backbone)
        self.tokenizer.save(path / "tokenizer.pt")
        if self.retriever is not None:
            self.retriever.save(path / "retrieval.json")

    @classmethod
    def load(cls, path: str | Path, device: str | torch.device = "cpu") -> SOKEGenerator:
        """Inverse of :meth:`save`."""
        from robostar_generator.tokenizer import MotionTokenizer

        path = Path(path)
        config = SOKEConfig(**ckpt.read_meta(path, KIND)["config"])
        network = SOKENetwork(config, ckpt.load_backbone(path, config.backbone))
        ckpt.load_weights(path, network)
        network.to(device).eval()
        tokenizer = MotionTokenizer.load(path / "tokenizer.pt", device=device)
        retr = path / "retrieval.json"
        retriever = SignRetriever.load(retr) if retr.is_file() else None
        return cls(network, tokenizer, retriever)
