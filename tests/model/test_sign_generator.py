"""The product API: generate, generate_stream, input handling, save/load."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from robostar_generator.model import (
    CheckpointError,
    EmptyTextError,
    Generation,
    LengthRangeError,
    PromptTruncatedWarning,
    SignGenerator,
    SignRetriever,
)
from robostar_generator.model.config import PARTS

from ._helpers import tiny_sign_generator


def _retriever() -> SignRetriever:
    rng = np.random.default_rng(0)
    protos = {w: {p: rng.integers(0, 96, size=7) for p in PARTS} for w in ("HELLO", "HOUSE")}
    return SignRetriever(protos)


def test_generate_returns_every_scale_and_the_decoded_motion() -> None:
    gen = tiny_sign_generator()
    out = gen.generate(["hello friend", "good morning"], lengths=[9, None])
    assert len(out) == 2 and all(isinstance(g, Generation) for g in out)
    g = out[0]
    assert g.divisors == (8, 4, 2, 1) and g.length == 9 and not g.length_predicted
    assert [len(s["body"]) for s in g.scales] == [2, 3, 5, 9]
    assert g.motion.data.shape == (36, 133) and g.motion.fps == 24.0 and g.motion.text == g.text
    assert out[1].length_predicted and 1 <= out[1].length <= gen.config.max_tokens
    for s in g.scales:
        for p in PARTS:
            assert (
                s[p].dtype == np.int64
                and s[p].min() >= 0
                and s[p].max() < gen.config.vocab_sizes[p]
            )


def test_generation_is_deterministic_and_batch_invariant() -> None:
    gen = tiny_sign_generator(seed=3)
    a = gen.generate(["one", "two three"], lengths=[7, 12])
    b = gen.generate(["two three"], lengths=[12])
    for s_a, s_b in zip(a[1].scales, b[0].scales, strict=True):
        for p in PARTS:
            np.testing.assert_array_equal(s_a[p], s_b[p])
    np.testing.assert_allclose(a[1].motion.data, b[0].motion.data, atol=1e-5)


def test_stream_yields_the_finest_scale_in_order() -> None:
    gen = tiny_sign_generator(seed=1)
    [full] = gen.generate(["stream me"], lengths=[11])
    chunks = list(gen.generate_stream("stream me", length=11, chunk_tokens=4))
    assert [c.start for c in chunks] == [0, 4, 8]
    assert [len(c.tokens["body"]) for c in chunks] == [4, 4, 3]
    assert [c.final for c in chunks] == [False, False, True] and chunks[0].length == 11
    for p in PARTS:
        np.testing.assert_array_equal(
            np.concatenate([c.tokens[p] for c in chunks]), full.scales[-1][p]
        )


@pytest.mark.parametrize("text", ["", "   ", "\n\t"])
def test_empty_text_raises(text: str) -> None:
    gen = tiny_sign_generator()
    with pytest.raises(EmptyTextError, match="empty"):
        gen.generate([text])
    with pytest.raises(EmptyTextError):
        next(gen.generate_stream(text))


def test_odd_inputs_work() -> None:
    gen = tiny_sign_generator()
    out = gen.generate(["Grüße aus Köln 2024!", "42", "zyxqv blorft", "你好"])
    assert all(np.isfinite(g.motion.data).all() for g in out)
    with pytest.raises(TypeError, match="list"):
        gen.generate("not a list")


def test_long_text_is_truncated_and_reported() -> None:
    gen = tiny_sign_generator()  # byte backbone limited to 512 tokens
    with pytest.warns(PromptTruncatedWarning):
        [g] = gen.generate(["word " * 200], lengths=[4])
    assert g.truncated
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        [g] = gen.generate(["short"], lengths=[4])
    assert not g.truncated


def test_bad_lengths_raise() -> None:
    gen = tiny_sign_generator()
    with pytest.raises(LengthRangeError, match="lengths\\[0\\]=0"):
        gen.generate(["a"], lengths=[0])
    with pytest.raises(LengthRangeError, match="25"):
        gen.generate(["a"], lengths=[25])
    with pytest.raises(LengthRangeError, match="2 lengths"):
        gen.generate(["a"], lengths=[3, 4])


def test_retrieval_cues_enter_the_prompt_and_can_be_switched_off() -> None:
    gen = tiny_sign_generator(retriever=_retriever())
    [g] = gen.generate(["Hello, my house!"], lengths=[3])
    assert g.retrieved == ["HELLO", "HOUSE"]
    assert g.prompt.startswith("Hello, my house! [SIGNS] HELLO B ")
    off = tiny_sign_generator(retriever=_retriever(), retrieval=False)
    [g] = off.generate(["Hello, my house!"], lengths=[3])
    assert g.retrieved == [] and g.prompt == "Hello, my house!"


def test_save_load_round_trip(tmp_path) -> None:
    gen = tiny_sign_generator(seed=5, retriever=_retriever())
    gen.save(tmp_path / "gen")
    again = SignGenerator.load(tmp_path / "gen")
    a = gen.generate(["hello there"], lengths=[10])[0]
    b = again.generate(["hello there"], lengths=[10])[0]
    for s_a, s_b in zip(a.scales, b.scales, strict=True):
        for p in PARTS:
            np.testing.assert_array_equal(s_a[p], s_b[p])
    np.testing.assert_allclose(a.motion.data, b.motion.data, atol=1e-6)
    assert b.retrieved == ["HELLO"]
    with pytest.raises(CheckpointError, match=r"generator\.json"):
        SignGenerator.load(tmp_path / "missing")


def test_sampling_controls() -> None:
    """Argmax is the default; temperature sampling is seeded; guidance w=1 is plain decoding."""
    from robostar_generator.model import Sampling

    gen = tiny_sign_generator(seed=4)
    greedy = gen.generate(["hello there"], lengths=[12])[0]
    same = gen.generate(["hello there"], lengths=[12], sampling=Sampling())[0]
    np.testing.assert_array_equal(greedy.scales[-1]["body"], same.scales[-1]["body"])
    hot = Sampling(temperature=1.5, seed=7)
    a = gen.generate(["hello there"], lengths=[12], sampling=hot)[0]
    b = gen.generate(["hello there"], lengths=[12], sampling=hot)[0]
    np.testing.assert_array_equal(a.scales[-1]["body"], b.scales[-1]["body"])  # seeded
    assert any((a.scales[m][p] != greedy.scales[m][p]).any() for m in range(4) for p in PARTS)
    top1 = gen.generate(["hello there"], lengths=[12], sampling=Sampling(1.0, top_k=1, seed=0))
    np.testing.assert_array_equal(top1[0].scales[-1]["body"], greedy.scales[-1]["body"])
    guided = gen.generate(["hello there"], lengths=[12], sampling=Sampling(guidance=3.0))[0]
    assert guided.motion.data.shape == greedy.motion.data.shape
    # the stream honours the same controls, and gives what generate gives
    chunks = list(gen.generate_stream("hello there", length=12, sampling=Sampling(guidance=3.0)))
    np.testing.assert_array_equal(
        np.concatenate([c.tokens["body"] for c in chunks]), guided.scales[-1]["body"]
    )
    with pytest.raises(Exception, match="temperature >= 0"):
        Sampling(temperature=-1.0)


def test_checkpoint_default_sampling_is_saved_and_used(tmp_path) -> None:
    """A checkpoint's tuned sampling is what generate and generate_stream use when a call
    passes none; an explicit Sampling() is still the paper's argmax; a bad entry is named."""
    import json

    from robostar_generator.model import Sampling

    gen = tiny_sign_generator(seed=4)
    greedy = gen.generate(["hello there"], lengths=[12])[0]
    guided = gen.generate(["hello there"], lengths=[12], sampling=Sampling(guidance=3.0))[0]
    assert any((guided.scales[m][p] != greedy.scales[m][p]).any() for m in range(4) for p in PARTS)
    gen.sampling = Sampling(guidance=3.0)
    gen.save(tmp_path / "gen")
    again = SignGenerator.load(tmp_path / "gen")
    assert again.sampling == Sampling(guidance=3.0)
    default = again.generate(["hello there"], lengths=[12])[0]
    for m in range(4):
        for p in PARTS:
            np.testing.assert_array_equal(default.scales[m][p], guided.scales[m][p])
    chunks = list(again.generate_stream("hello there", length=12))
    np.testing.assert_array_equal(
        np.concatenate([c.tokens["body"] for c in chunks]), guided.scales[-1]["body"]
    )
    plain = again.generate(["hello there"], lengths=[12], sampling=Sampling())[0]
    np.testing.assert_array_equal(plain.scales[-1]["body"], greedy.scales[-1]["body"])
    meta = json.loads((tmp_path / "gen" / "generator.json").read_text())
    meta["sampling"] = {"guidance": 0.0}
    (tmp_path / "gen" / "generator.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="sampling"):
        SignGenerator.load(tmp_path / "gen")


def test_unconditional_memory_is_reused_until_the_weights_change() -> None:
    """Guidance's empty-prompt memory is computed once, and recomputed after an update."""
    import torch

    from robostar_generator.model import Sampling

    gen = tiny_sign_generator(seed=4)
    samp = Sampling(guidance=3.0)
    first = gen._uncond(samp)
    assert gen._uncond(samp) is first  # reused
    with torch.no_grad():  # an optimiser-like in-place update of one weight
        next(p for p in gen.network.parameters() if p.ndim == 2).mul_(1.5)
    again = gen._uncond(samp)
    assert again is not first
    net = gen.network
    fresh = net.condition(net.encode_prompts([""]), None)
    torch.testing.assert_close(again.hidden, fresh.hidden)
    assert gen._uncond(Sampling()) is None


def test_the_objective_is_saved_apart_and_a_legacy_checkpoint_loads_unchanged(tmp_path) -> None:
    """A checkpoint keeps the architecture in "config" and the training objective in
    "objective"; one written before the split (objective fields inside "config", as the
    embedded default's) loads with the same objective and decodes the same tokens."""
    import json

    from robostar_generator.model import Objective, Sampling, SignGenerator
    from tests.models import tiny_generator_checkpoint

    new = tiny_generator_checkpoint(tmp_path / "new")
    meta = json.loads((new / "generator.json").read_text())
    assert "sc_max" not in meta["config"] and meta["objective"]["sc_max"] == 0.15
    assert set(meta["objective"]) == set(Objective.field_names())

    legacy = tmp_path / "legacy"
    legacy.mkdir()
    for f in new.iterdir():
        if f.is_file():
            (legacy / f.name).write_bytes(f.read_bytes())
    objective = dict(meta.pop("objective"), uncond_prob=0.1, sc_warmup=7)
    meta["config"] = {**meta["config"], **objective}
    (legacy / "generator.json").write_text(json.dumps(meta))

    a, b = SignGenerator.load(new), SignGenerator.load(legacy)
    assert b.objective.uncond_prob == 0.1 and b.objective.sc_warmup == 7
    assert a.config == b.config
    greedy = Sampling(guidance=1.0)
    for ga, gb in zip(
        a.generate(["hello friend", "where is it"], sampling=greedy),
        b.generate(["hello friend", "where is it"], sampling=greedy),
        strict=True,
    ):
        for sa, sb in zip(ga.scales, gb.scales, strict=True):
            assert all(np.array_equal(sa[p], sb[p]) for p in PARTS)

    b.save(tmp_path / "resaved")  # converted once: written in the new layout
    again = json.loads((tmp_path / "resaved" / "generator.json").read_text())
    assert "uncond_prob" not in again["config"] and again["objective"]["uncond_prob"] == 0.1
