"""Tokenised training examples and batches for the generator.

Each motion clip is encoded once by the (frozen) part-wise tokenizer into finest-scale tokens
(L_M = ceil(T / 4)); clips longer than ``max_tokens`` finest tokens are cut to their first
``max_tokens`` tokens (the length classifier has ``max_tokens`` classes). The coarser scales are
built with the tokenizer's pyramid (adaptive pooling + projection onto the FSQ grid, appendix
A.1). Batches pad every scale to the batch maximum with id 0 (masked by the lengths).
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from robostar_generator.model.config import PARTS
from robostar_generator.model.cue_memory import Cues, make_cues


@dataclass
class TokenizedExample:
    """One training sentence.

    Attributes:
        text: the sentence.
        scales: per scale, coarse to fine, {part: np.ndarray (L_m,) int64}.
        name: clip identifier.
    """

    text: str
    scales: list[dict[str, np.ndarray]]
    name: str = ""

    @property
    def length(self) -> int:
        """Finest-scale length L_M."""
        return len(self.scales[-1]["body"])


@dataclass
class GeneratorBatch:
    """A padded batch: prompts, per-scale {part: LongTensor (B, max L_m)}, lengths (B,), and
    the cue-memory batch (``None`` for models without one)."""

    prompts: list[str]
    scales: list[dict[str, torch.Tensor]]
    lengths: torch.Tensor
    cues: Cues | None = None

    def to(self, device: torch.device | str) -> GeneratorBatch:
        return GeneratorBatch(
            self.prompts,
            [{p: t.to(device) for p, t in s.items()} for s in self.scales],
            self.lengths.to(device),
            None if self.cues is None else self.cues.to(device),
        )


def tokenize_motions(
    motions: Sequence,
    tokenizer,
    divisors: Sequence[int],
    *,
    max_tokens: int = 100,
    batch_size: int = 32,
    progress: bool = True,
) -> list[TokenizedExample]:
    """Encode ``Motion`` clips and build their token pyramids.

    Args:
        motions: objects with ``data`` (T, 133), ``text`` and ``name``.
        tokenizer: the :class:`~robostar_generator.tokenizer.MotionTokenizer`.
        divisors: the generator's temporal divisors.
        max_tokens: cap on L_M; longer clips keep their first ``max_tokens`` tokens.
    """
    from robostar_generator.tokenizer import build_pyramid

    out: list[TokenizedExample] = []
    order = sorted(range(len(motions)), key=lambda i: len(motions[i].data))  # less padding
    done: dict[int, TokenizedExample] = {}
    bar = tqdm(total=len(motions), desc="tokenize", unit="clip", disable=not progress)
    for s in range(0, len(order), batch_size):
        idx = order[s : s + batch_size]
        T = max(len(motions[i].data) for i in idx)
        data = np.zeros((len(idx), T, 133), dtype=np.float32)
        n = []
        for b, i in enumerate(idx):
            data[b, : len(motions[i].data)] = motions[i].data
            n.append(len(motions[i].data))
        tokens, L = tokenizer.encode(data, n)
        L = L.clamp(max=max_tokens).cpu()
        tokens = {p: t[:, :max_tokens].cpu() for p, t in tokens.items()}
        pyr = build_pyramid(tokens, L, {p: q for p, q in tokenizer.quantizers.items()}, divisors)
        for b, i in enumerate(idx):
            scales = [
                {p: v.numpy().astype(np.int64) for p, v in sc.items()} for sc in pyr.sample(b)
            ]
            done[i] = TokenizedExample(motions[i].text, scales, getattr(motions[i], "name", ""))
        bar.update(len(idx))
    bar.close()
    out = [done[i] for i in range(len(motions))]
    return out


def collate(
    examples: Sequence[TokenizedExample],
    *,
    prompt: Callable[[str], str] | None = None,
    retrieval_dropout: float = 0.0,
    rng: random.Random | None = None,
    cues: Callable[[str], list] | None = None,
    tokens_per_cue: int = 10,
    uncond_prob: float = 0.0,
) -> GeneratorBatch:
    """Pad a list of examples into a :class:`GeneratorBatch`.

    Args:
        prompt: text -> conditioning prompt (the retriever's); ``None`` = the bare text.
        retrieval_dropout: per-sample probability of using the bare text instead (training
            only; paper 0.10).
        rng: the random source for the dropouts.
        cues: text -> ``[(word, {part: codes}), ...]`` for the cue memory (``None``: no cue
            batch); dropped together with the prompt's cues.
        tokens_per_cue: codes per part of one cue.
        uncond_prob: per-sample probability of an empty prompt and no cues (classifier-free
            guidance training).
    """
    M = len(examples[0].scales)
    prompts = []
    cue_lists: list[list] = []
    r = rng or random
    for ex in examples:
        if uncond_prob > 0 and r.random() < uncond_prob:
            prompts.append("")
            cue_lists.append([])
            continue
        drop = retrieval_dropout > 0 and r.random() < retrieval_dropout
        prompts.append(ex.text if prompt is None or drop else prompt(ex.text))
        cue_lists.append([] if cues is None or drop else cues(ex.text))
    scales = []
    for m in range(M):
        width = max(len(ex.scales[m]["body"]) for ex in examples)
        sc = {}
        for p in PARTS:
            t = torch.zeros(len(examples), width, dtype=torch.long)
            for b, ex in enumerate(examples):
                v = ex.scales[m][p]
                t[b, : len(v)] = torch.from_numpy(v)
            sc[p] = t
        scales.append(sc)
    lengths = torch.tensor([ex.length for ex in examples], dtype=torch.long)
    cue_batch = None if cues is None else make_cues(cue_lists, tokens_per_cue)
    return GeneratorBatch(prompts, scales, lengths, cue_batch)


def save_examples(examples: Sequence[TokenizedExample], path: str | Path) -> None:
    """Write tokenised examples to a torch file (a cache for repeated training runs)."""
    payload = [{"text": e.text, "name": e.name, "scales": e.scales} for e in examples]
    torch.save(payload, Path(path))


def load_examples(path: str | Path) -> list[TokenizedExample]:
    """Inverse of :func:`save_examples`."""
    payload = torch.load(Path(path), weights_only=False)
    return [TokenizedExample(d["text"], d["scales"], d["name"]) for d in payload]
