"""The next-scale autoregressive generator network (paper sec. 3.2, eq. 5).

p(Z | x) = prod_m prod_tau prod_p p_p(z_tau^(m,p) | C_x, Z^(<m), Z_<tau^(m))

Per scale m (coarse to fine), the decoder input at position tau is

    x_tau = [BOS_m if tau == 0 else sum_p Emb_p(z_{tau-1}^(m,p))] + scale_m + pos_tau + H_m[tau]

(disjoint part embeddings 96 / 192 / 192; H_m the cross-scale context of the preceding
scales). Self-attention is causal and sees only the current scale; text enters through
cross-attention. One shared hidden state feeds three part heads in parallel.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from robostar_core.pyramid import scale_lengths
from robostar_generator.model.backbone import EncodedText, LanguageBackbone
from robostar_generator.model.config import PARTS, GeneratorConfig
from robostar_generator.model.cross_scale import CrossScaleContext, alignment_indices
from robostar_generator.model.cue_memory import CueMemory, Cues, RelativeTime
from robostar_generator.model.exceptions import GeneratorConfigError, TokenRangeError
from robostar_generator.model.length import LengthPredictor, check_lengths, masked_mean
from robostar_generator.model.losses import (
    default_scale_weights,
    masked_token_ce,
    symmetric_info_nce,
    total_loss,
)
from robostar_generator.model.objective import Objective
from robostar_generator.model.sampling import Sampling, choose

Tokens = dict[str, torch.Tensor]  # {part: (B, L)} long


def batch_scale_lengths(L_M: torch.Tensor, divisors: tuple[int, ...]) -> list[torch.Tensor]:
    """:func:`robostar_core.pyramid.scale_lengths` of each sentence of a batch: one (B,) long
    tensor per scale, coarse -> fine, on ``L_M``'s device."""
    per = [scale_lengths(int(n), divisors) for n in L_M.reshape(-1).tolist()]  # (B, M)
    return [
        torch.tensor([p[m] for p in per], dtype=torch.long, device=L_M.device)
        for m in range(len(divisors))
    ]


@dataclass
class LossOutput:
    """Training losses of one batch (all scalars)."""

    total: torch.Tensor
    token_ce: list[dict[str, torch.Tensor]]
    length: torch.Tensor
    contrastive: torch.Tensor
    accuracy: list[dict[str, torch.Tensor]] = field(default_factory=list)


@dataclass
class DecodeStep:
    """One decoded position: scale m, position tau, the three tokens (B,) each."""

    scale: int
    position: int
    tokens: Tokens


class NextScaleGenerator(nn.Module):
    """Backbone + motion decoder + part embeddings / heads + cross-scale context + length.

    ``config`` is the architecture; ``objective`` (default: the paper's) what :meth:`forward`
    computes the training loss with (it owns no weights, so a loaded network with another
    objective decodes the same tokens).
    """

    def __init__(
        self,
        config: GeneratorConfig,
        backbone: LanguageBackbone,
        objective: Objective | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        self.objective = objective or Objective()
        self.objective.check_scales(config.num_scales)
        obj = self.objective
        self.backbone = backbone
        D = backbone.decoder_width or config.d_model
        M = config.num_scales
        self.d_model = D
        self.decoder = backbone.build_decoder(config)
        self.token_embed = nn.ModuleDict({p: nn.Embedding(config.vocab_sizes[p], D) for p in PARTS})
        self.bos = nn.Parameter(torch.randn(M, D) * 0.02)
        self.scale_embed = nn.Embedding(M, D)
        self.pos_embed = nn.Embedding(config.max_tokens, D)
        self.cross_scale = CrossScaleContext(M, D)
        self.heads = nn.ModuleDict({p: nn.Linear(D, config.vocab_sizes[p]) for p in PARTS})
        self.length = LengthPredictor(backbone.hidden_size, D, config.max_tokens)
        self.text_proj = nn.Linear(backbone.hidden_size, D)  # contrastive text embedding
        self.corruption = obj.corruption()
        self.scale_weights = obj.scale_weights or default_scale_weights(M)
        self.cue_memory = (
            CueMemory(
                D,
                backbone.hidden_size,
                max_cues=config.retrieval_top_k,
                tokens_per_cue=config.retrieval_tokens,
                word_dim=backbone.hidden_size,
            )
            if config.retrieval and config.retrieval_memory
            else None
        )
        self.time = RelativeTime(D) if config.relative_time else None
        # encodings of a frozen backbone never change: cached per prompt / word in training
        self._text_cache: dict[str, tuple[torch.Tensor, bool]] = {}
        self._word_cache: dict[str, torch.Tensor] = {}
        for emb in [*self.token_embed.values(), self.scale_embed, self.pos_embed]:
            nn.init.normal_(emb.weight, std=0.02)

    # --- conditioning -----------------------------------------------------------------
    def encode_prompts(self, prompts: Sequence[str]) -> EncodedText:
        """Backbone states of the prompts; a frozen backbone's are cached while training."""
        if not (self.backbone.frozen and self.training):
            return self.backbone.encode(list(prompts))
        missing = sorted({p for p in prompts if p not in self._text_cache})
        if missing:
            enc = self.backbone.encode(missing)
            for i, p in enumerate(missing):
                n = int(enc.mask[i].sum())
                self._text_cache[p] = (enc.hidden[i, :n].detach(), enc.truncated[i])
        rows = [self._text_cache[p] for p in prompts]
        S = max(h.shape[0] for h, _ in rows)
        hidden = rows[0][0].new_zeros(len(rows), S, rows[0][0].shape[-1])
        mask = torch.zeros(len(rows), S, dtype=torch.bool, device=hidden.device)
        for i, (h, _) in enumerate(rows):
            hidden[i, : h.shape[0]] = h
            mask[i, : h.shape[0]] = True
        return EncodedText(hidden, mask, [t for _, t in rows])

    def word_vectors(self, words: list[list[str]], K: int) -> torch.Tensor:
        """(B, K, H) mean-pooled encodings of each cue's word alone (zeros at padding)."""
        flat = sorted({w for ws in words for w in ws})
        cache = self._word_cache if self.backbone.frozen else {}
        missing = [w for w in flat if w not in cache]
        if missing:
            enc = self.backbone.encode([w.lower() for w in missing])
            pooled = masked_mean(enc.hidden, enc.mask)
            for w, v in zip(missing, pooled, strict=True):
                cache[w] = v.detach() if self.backbone.frozen else v
        H = self.backbone.hidden_size
        device = self.bos.device
        out = torch.zeros(len(words), K, H, device=device)
        for b, ws in enumerate(words):
            for k, w in enumerate(ws[:K]):
                out[b, k] = cache[w].to(device)
        return out

    def condition(self, text: EncodedText, cues: Cues | None) -> EncodedText:
        """C_x: the text states, followed by the cue memory rows when the model has one."""
        if self.cue_memory is None or cues is None:
            return text
        K = min(cues.mask.shape[1], self.cue_memory.max_cues)
        cues = cues.truncate(K)
        wv = self.word_vectors(cues.words, K)
        rows, mask = self.cue_memory(cues, self.embed_tokens, wv, self.time)
        hidden = torch.cat([text.hidden, rows.to(text.hidden.dtype)], dim=1)
        return EncodedText(hidden, torch.cat([text.mask, mask], dim=1), text.truncated)

    # --- building blocks --------------------------------------------------------------
    def new_parameters(self) -> list[nn.Parameter]:
        """Everything not from a pretrained checkpoint (trained at the higher lr)."""
        pre = {id(p) for p in self.backbone.pretrained_parameters()}
        return [p for p in self.parameters() if id(p) not in pre]

    def embed_tokens(self, tokens: Tokens) -> torch.Tensor:
        """sum_p Emb_p(z^(p)): {part: (B, L)} -> (B, L, D)."""
        return sum(self.token_embed[p](tokens[p]) for p in PARTS)

    def relative_time(self, t: torch.Tensor, L_m: torch.Tensor) -> torch.Tensor:
        """Relative-time embedding of positions t (T,) of scale lengths L_m (B,): (B, T, D)."""
        assert self.time is not None
        u = (t.float()[None] + 0.5) / L_m.float()[:, None]
        return self.time(u.clamp(max=1.0))

    def decoder_inputs(
        self, m: int, tokens: Tokens, H_m: torch.Tensor, L_m: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Teacher-forced inputs of scale m: shifted embeddings + scale + pos + H_m (+ relative
        time with ``relative_time``, from the scale lengths L_m (B,)), (B, L, D)."""
        B, L, _ = H_m.shape
        prev = self.embed_tokens({p: t[:, : L - 1] for p, t in tokens.items()})  # (B, L-1, D)
        x = torch.cat([self.bos[m].expand(B, 1, -1), prev], dim=1)
        x = x + self.scale_embed.weight[m] + self.pos_embed.weight[:L] + H_m
        if self.time is not None and L_m is not None:
            x = x + self.relative_time(torch.arange(L, device=x.device), L_m)
        return x

    def step_input(
        self,
        m: int,
        t: int,
        prev: Tokens | None,
        H_t: torch.Tensor,
        L_m: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Input of position t alone, (B, 1, D); ``prev`` = tokens of t - 1 ({part: (B,)}),
        ``H_t`` = the cross-scale context at t, (B, D); ``L_m`` the scale lengths (B,)."""
        B = H_t.shape[0]
        x = self.bos[m].expand(B, -1) if prev is None else self.embed_tokens(prev)
        x = (x + self.scale_embed.weight[m] + self.pos_embed.weight[t] + H_t)[:, None]
        if self.time is not None and L_m is not None:
            x = x + self.relative_time(torch.tensor([t], device=x.device), L_m)
        return x

    def part_logits(self, h: torch.Tensor) -> dict[str, torch.Tensor]:
        """Shared hidden state (B, L, D) -> {part: (B, L, K_p)} in parallel."""
        return {p: self.heads[p](h) for p in PARTS}

    def check_tokens(self, scales: list[Tokens], lengths: torch.Tensor) -> None:
        """Raise :class:`TokenRangeError` for a wrong number of scales, shape or id."""
        if len(scales) != self.config.num_scales:
            raise TokenRangeError(
                f"got {len(scales)} scales, divisors {self.config.divisors} need "
                f"{self.config.num_scales}"
            )
        check_lengths(lengths, self.config.max_tokens)
        for m, (tok, L) in enumerate(
            zip(scales, batch_scale_lengths(lengths, self.config.divisors), strict=True)
        ):
            for p in PARTS:
                t = tok[p]
                if t.ndim != 2 or t.shape[0] != lengths.shape[0] or t.shape[1] < int(L.max()):
                    raise TokenRangeError(
                        f"scale {m} part {p!r} tokens have shape {tuple(t.shape)}; need "
                        f"(B={lengths.shape[0]}, >= {int(L.max())})"
                    )
                if t.numel() and (int(t.min()) < 0 or int(t.max()) >= self.config.vocab_sizes[p]):
                    raise TokenRangeError(
                        f"scale {m} part {p!r} has ids in [{int(t.min())}, {int(t.max())}], "
                        f"vocabulary is [0, {self.config.vocab_sizes[p]})"
                    )

    # --- training ---------------------------------------------------------------------
    def forward(
        self,
        text: EncodedText | Sequence[str],
        scales: list[Tokens],
        lengths: torch.Tensor,
        *,
        step: int = 0,
        generator: torch.Generator | None = None,
        cues: Cues | None = None,
    ) -> LossOutput:
        """Teacher-forced losses of appendix A.3.

        Args:
            text: encoded prompts (B, S, H), or the prompts themselves (encoded here, so that a
                DistributedDataParallel wrapper sees the backbone inside its forward).
            cues: retrieved prototypes for the cue memory (``retrieval_memory`` models).
            scales: ground-truth pyramid, coarse to fine, {part: (B, L_m_pad)} long each
                (padding positions may hold any valid id).
            lengths: (B,) finest-scale lengths L_M.
            step: optimizer update (SC / GCC schedules; applied only in ``train()`` mode).
        """
        obj = self.objective
        if not isinstance(text, EncodedText):
            text = self.encode_prompts(list(text))
        text = self.condition(text, cues)
        ce: list[dict[str, torch.Tensor]] = []
        acc: list[dict[str, torch.Tensor]] = []
        for tok, valid, logits in self.teacher_forced(
            text, scales, lengths, step=step, generator=generator
        ):
            ce.append({p: masked_token_ce(logits[p], tok[p], valid) for p in PARTS})
            vf = valid.float()
            acc.append(
                {p: ((logits[p].argmax(-1) == tok[p]).float() * vf).sum() / vf.sum() for p in PARTS}
            )
        pooled = masked_mean(text.hidden, text.mask)
        len_loss = self.length.loss(
            self.length(pooled), lengths, smoothing=obj.length_label_smoothing
        )
        con_loss = symmetric_info_nce(
            self.text_proj(pooled), self.motion_embedding(scales[-1], lengths), obj.contrastive_tau
        )
        total = total_loss(
            ce,
            scale_weights=self.scale_weights,
            part_weights=dict(zip(PARTS, obj.part_weights, strict=True)),
            length_loss=len_loss,
            contrastive_loss=con_loss,
            length_weight=obj.length_weight,
            contrastive_weight=obj.contrastive_weight,
        )
        return LossOutput(total, ce, len_loss, con_loss, acc)

    def teacher_forced(
        self,
        text: EncodedText,
        scales: list[Tokens],
        lengths: torch.Tensor,
        *,
        step: int = 0,
        generator: torch.Generator | None = None,
    ) -> Iterator[tuple[Tokens, torch.Tensor, dict[str, torch.Tensor]]]:
        """Scale by scale, coarse to fine: (targets {part: (B, L_m)}, valid (B, L_m),
        logits {part: (B, L_m, K_p)}).

        Contexts of finer scales are the ground truth, after SC (from this pass's argmax) and
        GCC when the module is in ``train()`` mode.
        """
        self.check_tokens(scales, lengths)
        cfg = self.config
        lens = batch_scale_lengths(lengths, cfg.divisors)
        contexts: list[torch.Tensor] = []
        for m in range(cfg.num_scales):
            width = int(lens[m].max())
            tok = {p: scales[m][p][:, :width] for p in PARTS}
            valid = torch.arange(width, device=lengths.device)[None] < lens[m][:, None]
            H_m = self.cross_scale(m, contexts, lens[:m], lens[m], width)
            x = self.decoder_inputs(m, tok, H_m, lens[m])
            h, _ = self.decoder(x, text.hidden, text.mask)
            logits = self.part_logits(h)
            yield tok, valid, logits
            if m + 1 < cfg.num_scales:
                ctx = tok
                if self.training:
                    pred = {p: logits[p].detach().argmax(-1) for p in PARTS}
                    ctx = self.corruption(tok, pred, valid, cfg.vocab_sizes, step, generator)
                contexts.append(self.embed_tokens(ctx))

    def motion_embedding(self, finest: Tokens, lengths: torch.Tensor) -> torch.Tensor:
        """Contrastive motion embedding: part embeddings mixed 0.2/0.4/0.4, mean-pooled, (B, D)."""
        width = finest[PARTS[0]].shape[1]
        w = self.objective.contrastive_part_weights
        e = sum(wp * self.token_embed[p](finest[p]) for wp, p in zip(w, PARTS, strict=True))
        valid = torch.arange(width, device=lengths.device)[None] < lengths[:, None]
        return masked_mean(e, valid)

    # --- inference --------------------------------------------------------------------
    @torch.no_grad()
    def predict_lengths(self, text: EncodedText) -> torch.Tensor:
        """Argmax finest-scale length (B,) in [1, max_tokens]."""
        return self.length.predict(self.length(masked_mean(text.hidden, text.mask)))

    def _guided(
        self,
        text: EncodedText,
        lengths: torch.Tensor,
        sampling: Sampling | None,
        uncond: EncodedText | None,
    ) -> tuple[EncodedText, torch.Tensor, torch.Generator | None]:
        """The batch to decode: with guidance, the conditional and the unconditional memory
        stacked to 2B (padded to one memory length); and the sampling generator."""
        gen = None
        if sampling is not None and sampling.seed is not None:
            gen = torch.Generator(device=lengths.device).manual_seed(sampling.seed)
        if sampling is None or not sampling.guided:
            return text, lengths, gen
        if uncond is None:
            raise GeneratorConfigError("classifier-free guidance needs the unconditional memory")
        B, S, _ = text.hidden.shape
        uncond = EncodedText(
            uncond.hidden.expand(B, -1, -1), uncond.mask.expand(B, -1), uncond.truncated
        )
        S2 = max(S, uncond.hidden.shape[1])

        def pad(e: EncodedText) -> tuple[torch.Tensor, torch.Tensor]:
            n = S2 - e.hidden.shape[1]
            return F.pad(e.hidden, (0, 0, 0, n)), F.pad(e.mask, (0, n), value=False)

        (hc, mc), (hu, mu) = pad(text), pad(uncond)
        both = EncodedText(torch.cat([hc, hu]), torch.cat([mc, mu]), text.truncated * 2)
        return both, torch.cat([lengths, lengths]), gen

    def _choose(
        self, logits: dict[str, torch.Tensor], sampling: Sampling | None, gen, batch: int
    ) -> Tokens:
        """One token per part for the ``batch`` real samples (repeated for the guided half)."""
        tok = {p: choose(logits[p], sampling, gen) for p in PARTS}
        if tok[PARTS[0]].shape[0] != batch:  # guided: both halves continue with the same token
            tok = {p: torch.cat([v, v]) for p, v in tok.items()}
        return tok

    @torch.no_grad()
    def iter_decode(
        self,
        text: EncodedText,
        lengths: torch.Tensor,
        *,
        use_cache: bool = True,
        sampling: Sampling | None = None,
        uncond: EncodedText | None = None,
        prefix: Sequence[Tokens] = (),
    ) -> Iterator[DecodeStep]:
        """Decoding scale by scale, yielding every position as it is decoded.

        All samples of the batch decode up to the batch's longest L_m; positions past a
        sample's own L_m are padding (causal attention keeps them from affecting valid ones).
        With ``use_cache`` each scale keeps a KV cache; otherwise every step re-runs the
        whole prefix (the reference the cache must reproduce token for token). Tokens are the
        argmax unless ``sampling`` says otherwise (:mod:`robostar_generator.model.sampling`;
        guidance needs ``uncond``, the memory of an empty prompt without cues, (1, S', H)).

        ``prefix`` teacher-forces the first ``len(prefix)`` scales: {part: (B, >= L_m)} ids each,
        taken as decoded (and yielded) instead of predicted, e.g. a ground-truth pyramid, to
        measure how well the finer scales are predicted from it (``scripts/forced_scales.py``).
        """
        check_lengths(lengths, self.config.max_tokens)
        n_real = len(lengths)
        forced = self._check_prefix(prefix, lengths)
        text, lengths, gen = self._guided(text, lengths, sampling, uncond)
        lens = batch_scale_lengths(lengths, self.config.divisors)
        contexts: list[torch.Tensor] = []
        memory_kv = self.decoder.memory_kv(text.hidden, text.mask) if use_cache else None
        for m in range(self.config.num_scales):
            width = int(lens[m].max())
            H_m = self.cross_scale(m, contexts, lens[:m], lens[m], width)
            out = {
                p: torch.zeros(len(lengths), width, dtype=torch.long, device=lengths.device)
                for p in PARTS
            }
            if m < len(forced):  # teacher-forced: both guidance halves read the given ids
                reps = len(lengths) // n_real
                out = {p: forced[m][p][:, :width].repeat(reps, 1) for p in PARTS}
                for t in range(width):
                    yield DecodeStep(m, t, {p: v[:n_real, t] for p, v in out.items()})
                contexts.append(self.embed_tokens(out))
                continue
            cache = self.decoder.new_cache(text.hidden, memory_kv) if use_cache else None
            prev, inputs = None, []
            for t in range(width):
                x_t = self.step_input(m, t, prev, H_m[:, t], lens[m])  # (B, 1, D)
                if use_cache:
                    h, cache = self.decoder(x_t, text.hidden, text.mask, cache, use_cache=True)
                else:
                    inputs.append(x_t)
                    h, _ = self.decoder(torch.cat(inputs, 1), text.hidden, text.mask)
                logits = self.part_logits(h[:, -1])
                prev = self._choose(logits, sampling, gen, len(lengths))
                for p in PARTS:
                    out[p][:, t] = prev[p]
                yield DecodeStep(m, t, {p: v[:n_real] for p, v in prev.items()})
            if m + 1 < self.config.num_scales:
                contexts.append(self.embed_tokens(out))

    def _check_prefix(self, prefix: Sequence[Tokens], lengths: torch.Tensor) -> list[Tokens]:
        """The teacher-forced scales as long tensors on the lengths' device (at most the
        coarser scales: the finest is what is decoded)."""
        if len(prefix) >= self.config.num_scales:
            raise TokenRangeError(
                f"a prefix of {len(prefix)} scales leaves nothing to decode "
                f"({self.config.num_scales} scales)"
            )
        scales = [
            {p: torch.as_tensor(s[p], dtype=torch.long, device=lengths.device) for p in PARTS}
            for s in prefix
        ]
        if scales:  # shapes and ids checked as for training
            full = scales + [
                {p: torch.zeros(len(lengths), int(L.max()), dtype=torch.long) for p in PARTS}
                for L in batch_scale_lengths(lengths, self.config.divisors)[len(scales) :]
            ]
            self.check_tokens(full, lengths)
        return scales

    @torch.no_grad()
    def iter_decode_wavefront(
        self,
        text: EncodedText,
        lengths: torch.Tensor,
        *,
        sampling: Sampling | None = None,
        uncond: EncodedText | None = None,
    ) -> Iterator[DecodeStep]:
        """The tokens of :meth:`iter_decode`, each decoded as soon as what it depends on exists.

        Position t of scale m depends on its own scale's prefix and, through the cross-scale
        context, on position j_k(t) = floor(t L_k / L_m) of every coarser scale k < m (zero-order
        alignment, appendix A.1), never on later coarse positions. So the finest scale can start
        after a few coarse positions instead of after every coarser scale: the conditional
        p(z_t^(m) | C_x, Z^(<m), Z_<t^(m)) of every token is unchanged, only the order of the
        computation differs. Decoding proceeds finest position by finest position, pulling in
        the coarser positions each one needs; the coarse positions no finest position needs come
        last. Streaming uses it: the first finest tokens (and motion frames) come after a few
        decoder steps, not after all coarser scales (KV caches always on).
        """
        check_lengths(lengths, self.config.max_tokens)
        n_real = len(lengths)
        text, lengths, gen = self._guided(text, lengths, sampling, uncond)
        M = self.config.num_scales
        lens = batch_scale_lengths(lengths, self.config.divisors)
        widths = [int(L.max()) for L in lens]
        B = len(lengths)
        dev = lengths.device
        contexts = [torch.zeros(B, widths[k], self.d_model, device=dev) for k in range(M - 1)]
        # sources[m][k]: (B, width_m) positions of scale k that position t of scale m reads
        sources = [
            [alignment_indices(lens[k], lens[m], widths[m]) for k in range(m)] for m in range(M)
        ]
        need = [[src.max(0).values for src in sources[m]] for m in range(M)]  # (width_m,) each
        memory_kv = self.decoder.memory_kv(text.hidden, text.mask)  # shared by every scale
        caches = [self.decoder.new_cache(text.hidden, memory_kv) for _ in range(M)]
        state = {"pos": [0] * M, "cache": caches, "prev": [None] * M}

        def advance(m: int) -> Iterator[DecodeStep]:
            t = state["pos"][m]
            for k in range(m):
                while state["pos"][k] <= int(need[m][k][t]):
                    yield from advance(k)
            H_t = self.cross_scale.at(m, contexts[:m], [src[:, t] for src in sources[m]], B)
            x_t = self.step_input(m, t, state["prev"][m], H_t, lens[m])
            h, state["cache"][m] = self.decoder(
                x_t, text.hidden, text.mask, state["cache"][m], use_cache=True
            )
            logits = self.part_logits(h[:, -1])
            tok = self._choose(logits, sampling, gen, B)
            state["prev"][m] = tok
            if m + 1 < M:
                contexts[m][:, t] = self.embed_tokens({p: v[:, None] for p, v in tok.items()})[:, 0]
            state["pos"][m] = t + 1
            yield DecodeStep(m, t, {p: v[:n_real] for p, v in tok.items()})

        for _ in range(widths[-1]):
            yield from advance(M - 1)
        for m in range(M - 1):  # coarse positions no finest position needed
            while state["pos"][m] < widths[m]:
                yield from advance(m)

    @torch.no_grad()
    def decode(
        self,
        text: EncodedText,
        lengths: torch.Tensor,
        *,
        use_cache: bool = True,
        sampling: Sampling | None = None,
        uncond: EncodedText | None = None,
        prefix: Sequence[Tokens] = (),
    ) -> list[Tokens]:
        """All scales, coarse to fine, {part: (B, L_m_pad)} each (see :meth:`iter_decode`)."""
        check_lengths(lengths, self.config.max_tokens)
        lens = batch_scale_lengths(lengths, self.config.divisors)
        out = [
            {p: torch.zeros(len(lengths), int(L.max()), dtype=torch.long) for p in PARTS}
            for L in lens
        ]
        steps = self.iter_decode(
            text, lengths, use_cache=use_cache, sampling=sampling, uncond=uncond, prefix=prefix
        )
        for s in steps:
            for p in PARTS:
                out[s.scale][p][:, s.position] = s.tokens[p].cpu()
        return out
