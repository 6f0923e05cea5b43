"""A sentence as a stream of token pyramids: what the generator node publishes, without ROS.

:func:`token_stream` turns :meth:`SignGenerator.generate_stream` into
:class:`~robostar_core.interfaces.UtteranceTokens` chunks (the finest scale growing, the
coarser scales as far as wavefront decoding has got, the last chunk complete);
:func:`override_sampling` applies the node's sampling parameters over the checkpoint's tuned
values; :func:`model_id` names a checkpoint by content.
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from robostar_core import pyramid
from robostar_core.interfaces import UtteranceTokens
from robostar_generator.sign_check import Insertion, SignCheck
from robostar_generator.spelling import plan_spelling, spell_frames

__all__ = ["known_word_test", "model_id", "override_sampling", "token_stream"]


def model_id(path: Path) -> str:
    """'<dir name>@<sha256 of generator.json + weights.pt, 12 hex>'."""
    h = hashlib.sha256()
    for f in ("generator.json", "weights.pt"):
        p = path / f
        if p.is_file():
            h.update(p.read_bytes())
    return f"{path.name}@{h.hexdigest()[:12]}"


def known_word_test(generator: Any) -> Callable[[str], bool] | None:
    """``word -> True if the generator's sign dictionary has it`` (its retriever's lookup, with
    the lemma fallback); ``None`` for a checkpoint without a dictionary."""
    retriever = getattr(generator, "retriever", None)
    if retriever is None:
        return None
    return lambda word: retriever.lookup(word) is not None


def override_sampling(
    base: Any, *, guidance: float, temperature: float, top_k: int, seed: int
) -> Any:
    """``base`` (a :class:`~robostar_generator.model.Sampling`) with every non-negative
    node parameter replacing its field (negative = keep the checkpoint's value)."""
    import dataclasses

    changes: dict[str, Any] = {}
    if guidance >= 0:
        changes["guidance"] = guidance
    if temperature >= 0:
        changes["temperature"] = temperature
    if top_k >= 0:
        changes["top_k"] = top_k
    if seed >= 0:
        changes["seed"] = seed
    return dataclasses.replace(base, **changes)


def token_stream(
    generator: Any,
    text: str,
    *,
    max_length: int = 0,
    chunk_tokens: int = 4,
    stream: bool = True,
    model: str = "",
    known: Callable[[str], bool] | None = None,
    check: SignCheck | None = None,
    on_check: Callable[[list[Insertion]], None] | None = None,
) -> Iterator[UtteranceTokens]:
    """Generate one sentence as a stream of UtteranceTokens (the last one complete).

    Every chunk carries the tokens produced so far: the finest scale ``chunk_tokens`` more each
    time, the coarser scales as far as wavefront decoding has got (complete in the last chunk;
    one chunk with everything if ``stream`` is False).
    A predicted length above ``max_length`` (> 0) is capped: generation restarts with
    ``L_M = max_length`` before any finest-scale token is published.

    ``known`` (a word -> "the sign dictionary has it" test) turns fingerspelling on: the words
    it rejects are left out of the model's text and every chunk carries them with their
    predicted frames (:mod:`robostar_generator.spelling`); the retarget stage splices them in.

    ``check`` (a :class:`~robostar_generator.sign_check.SignCheck`) makes every dictionary word
    signed: chunks go out while at most ``check.hold_tokens`` finest tokens are available, the
    rest waits for the complete pyramid, whose missing words' signs are put in before it goes
    out as one complete message (its finest scale then longer than the earlier chunks said;
    their tokens are its prefix). ``on_check`` is called with the insertions made.
    """
    cfg = generator.config
    plan = plan_spelling(text, known) if known is not None else None
    length = None
    if plan is not None:
        text, length = plan.model_input(text)
    step = chunk_tokens if stream else cfg.max_tokens
    while True:
        chunks = generator.generate_stream(text, length=length, chunk_tokens=step)
        first = next(chunks)
        if length is None and 0 < max_length < first.length:
            chunks.close()
            length = max_length
            continue
        break
    L = first.length
    fpt = int(generator.tokenizer.factor)
    spelled = spell_frames(plan, L * fpt, fps=float(cfg.fps)) if plan is not None else ()
    lens = tuple(pyramid.scale_lengths(L, cfg.divisors))
    parts = ("body", "left_hand", "right_hand")
    finest: dict[str, list[np.ndarray]] = {p: [] for p in parts}
    published = 0
    for chunk in itertools.chain([first], chunks):
        for p in parts:
            finest[p].append(chunk.tokens[p])
        n = sum(len(t) for t in finest["body"])
        if check is not None and n < L and n > check.hold_tokens:
            continue  # held back until the sign check has the whole sentence
        coarse = {p: [c[p] for c in chunk.coarse] for p in parts}  # prefixes while streaming
        tokens = {p: np.concatenate(coarse[p] + finest[p]).astype(np.int64) for p in parts}
        scale_lengths, available = lens, (*(len(c) for c in coarse["body"]), n)
        if check is not None and n == L:
            whole = {p: np.concatenate(finest[p]) for p in parts}
            amended, inserts = check.amend(whole, text, earliest=published)
            if on_check is not None:
                on_check(inserts)
            if inserts:
                scales = check.pyramid(amended, tuple(cfg.divisors))
                tokens = {p: np.concatenate([s[p] for s in scales]) for p in parts}
                scale_lengths = available = tuple(len(s["body"]) for s in scales)
                n = scale_lengths[-1]
        published = n
        yield UtteranceTokens(
            divisors=tuple(cfg.divisors),
            scale_lengths=scale_lengths,
            tokens=tokens,
            vocab_sizes=dict(cfg.vocab_sizes),
            motion_fps=float(cfg.fps),
            frames_per_token=fpt,
            finest_available=n,
            model_id=model,
            scale_available=available,
            spelled=spelled,
        )
