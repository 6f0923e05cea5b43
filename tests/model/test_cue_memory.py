"""The retrieval cue memory: the decoder reads the cues; batches, dropout, save/load."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
import torch

from robostar_generator.model import SignGenerator, SignRetriever
from robostar_generator.model.config import PARTS
from robostar_generator.model.cue_memory import make_cues
from robostar_training.dataset import TokenizedExample, collate

from ._helpers import random_pyramid, tiny_sign_generator


def _retriever(k: int = 4) -> SignRetriever:
    rng = np.random.default_rng(0)
    words = ("HELLO", "HOUSE", "FRIEND", "GOOD")
    protos = {w: {p: rng.integers(0, 96, size=7) for p in PARTS} for w in words}
    return SignRetriever(protos, top_k=k)


def _gen(seed: int = 0) -> SignGenerator:
    return tiny_sign_generator(
        seed, retriever=_retriever(), retrieval_memory=True, retrieval_top_k=4
    )


def test_make_cues_pads_slots_and_keeps_words() -> None:
    a = [("HELLO", {p: np.arange(10) for p in PARTS})]
    cues = make_cues([a, [], a + a], tokens_per_cue=10)
    assert cues.slots.tolist() == [[True, False], [False, False], [True, True]]
    assert cues.tokens["body"].shape == (3, 2, 10) and cues.words == [["HELLO"], [], ["HELLO"] * 2]
    assert make_cues([[], []], 10).mask.shape == (2, 1, 10)  # never an empty axis
    short = [("A", {p: np.arange(3) for p in PARTS}), ("B", {p: np.arange(5) for p in PARTS})]
    native = make_cues([short], tokens_per_cue=0)  # native lengths: padded to the longest
    assert native.mask.sum(-1).tolist() == [[3, 5]] and native.tokens["body"].shape == (1, 2, 5)


def test_relative_times_follow_the_concatenated_cues() -> None:
    from robostar_generator.model.cue_memory import CueMemory

    short = [("A", {p: np.arange(3) for p in PARTS}), ("B", {p: np.arange(1) for p in PARTS})]
    u = CueMemory.relative_times(make_cues([short], 0).mask)
    np.testing.assert_allclose(u[0, 0].numpy(), [0.125, 0.375, 0.625])
    np.testing.assert_allclose(u[0, 1, 0].numpy(), 0.875)


def test_native_length_cues_with_relative_time_are_read() -> None:
    rng = np.random.default_rng(1)
    protos = {w: {p: rng.integers(0, 96, size=n) for p in PARTS}
              for w, n in (("HELLO", 4), ("HOUSE", 7))}  # fmt: skip
    retriever = SignRetriever(protos, top_k=4, tokens_per_part=0)
    assert len(retriever.prototypes["HOUSE"]["body"]) == 7  # own length kept
    gen = tiny_sign_generator(3, retriever=retriever, retrieval_memory=True, retrieval_top_k=4,
                              retrieval_tokens=0, relative_time=True)  # fmt: skip
    net = gen.network.eval()
    lengths = torch.tensor([9])
    scales = random_pyramid(gen.config, lengths)
    cues = gen.cues(["hello house"])
    assert cues.mask.sum().item() == 11
    with torch.no_grad():
        base = net(["hello house"], scales, lengths, cues=cues).total
        cues.tokens["body"][0, 0, 1] = (cues.tokens["body"][0, 0, 1] + 3) % 96
        changed = net(["hello house"], scales, lengths, cues=cues).total
    assert abs(float(base - changed)) > 1e-6
    [g] = gen.generate(["hello house"], lengths=[9])
    chunks = list(gen.generate_stream("hello house", length=9))
    np.testing.assert_array_equal(np.concatenate([c.tokens["body"] for c in chunks]),
                                  g.scales[-1]["body"])  # fmt: skip


def test_prompt_is_the_bare_sentence_and_cues_are_memory_rows() -> None:
    gen = _gen()
    text = "hello good friend"
    assert gen.prompt(text)[0] == text  # no serialised codes in the text
    cues = gen.cues([text])
    assert cues is not None and cues.words == [["HELLO", "GOOD", "FRIEND"]]
    net = gen.network.eval()
    enc = net.encode_prompts([text])
    cond = net.condition(enc, cues)
    n_rows = 3 * gen.config.retrieval_tokens
    assert cond.hidden.shape[1] == enc.hidden.shape[1] + n_rows
    assert int(cond.mask.sum()) == int(enc.mask.sum()) + n_rows


def test_the_decoder_reads_the_cue_codes() -> None:
    """Changing only a cue's motion codes changes the teacher-forced logits."""
    gen = _gen(seed=1)
    net = gen.network.eval()
    lengths = torch.tensor([9])
    scales = random_pyramid(gen.config, lengths)
    cues = gen.cues(["hello house"])
    with torch.no_grad():
        base = net(["hello house"], scales, lengths, cues=cues).total
        cues.tokens["right_hand"][0, 1] = (cues.tokens["right_hand"][0, 1] + 5) % 192
        changed = net(["hello house"], scales, lengths, cues=cues).total
    assert not torch.isclose(base, changed)


def test_collate_drops_cues_with_the_prompt_and_for_guidance() -> None:
    gen = _gen()
    ex = [
        TokenizedExample("hello friend", [{p: np.zeros(2, np.int64) for p in PARTS}] * 4)
        for _ in range(200)
    ]
    batch = collate(
        ex,
        prompt=lambda t: gen.prompt(t)[0],
        retrieval_dropout=0.25,
        rng=random.Random(0),
        cues=gen.cue_list,
        tokens_per_cue=gen.config.retrieval_tokens,
        uncond_prob=0.2,
    )
    with_cues = batch.cues.slots.any(1)
    empty = torch.tensor([p == "" for p in batch.prompts])
    assert not (with_cues & empty).any()  # an unconditional sample has no cues either
    assert 0.1 < float(empty.float().mean()) < 0.3
    assert 0.45 < float(with_cues.float().mean()) < 0.75  # (1 - 0.2) * (1 - 0.25) = 0.6


def test_save_load_round_trip_generates_the_same(tmp_path: Path) -> None:
    gen = _gen(seed=2)
    gen.provenance = {"data_fingerprint": "synthsign0-0123456789abcdef"}
    a = gen.generate(["hello good house"], lengths=[10])[0]
    gen.save(tmp_path / "g")
    back = SignGenerator.load(tmp_path / "g")
    assert back.provenance == gen.provenance
    b = back.generate(["hello good house"], lengths=[10])[0]
    for s_a, s_b in zip(a.scales, b.scales, strict=True):
        for p in PARTS:
            np.testing.assert_array_equal(s_a[p], s_b[p])


@pytest.mark.parametrize("k", [2])
def test_more_matches_than_slots_are_cut_to_top_k(k: int) -> None:
    gen = tiny_sign_generator(0, retriever=_retriever(k), retrieval_memory=True, retrieval_top_k=k)
    assert len(gen.cue_list("hello house friend good")) == k
