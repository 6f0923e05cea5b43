"""SOKE-style flat AR baseline: loss falls, EOS length, weighted inputs, retrieval, save/load."""

from __future__ import annotations

import random

import numpy as np
import pytest
import torch

from robostar_baselines import (
    BaselineCheckpointError,
    BaselineConfigError,
    BaselineInputError,
    BaselineTrainConfig,
    SOKEConfig,
    SOKEGenerator,
    checkpoint_kind,
    load_generator,
    train_baseline,
)
from robostar_generator.model.exceptions import EmptyTextError
from robostar_generator.model.retrieval import SEPARATOR, build_from_motions
from robostar_training import tokenize_motions

from ._toy import tiny_backbone, tiny_tokenizer, toy_corpus, toy_motions


def _config(**kw) -> SOKEConfig:
    base = dict(
        d_model=32, n_layers=1, n_heads=2, d_ff=64, dropout=0.0, max_tokens=16,
        backbone=tiny_backbone(),
    )  # fmt: skip
    base.update(kw)
    return SOKEConfig(**base)


@pytest.fixture(scope="module")
def data():
    tok = tiny_tokenizer("vq")
    examples = tokenize_motions(toy_motions(16), tok, (1,), max_tokens=16, progress=False)
    retriever = build_from_motions(toy_corpus().dictionary, tok)
    return tok, examples, retriever


def test_training_lowers_the_loss(data) -> None:
    tok, examples, retriever = data
    torch.manual_seed(0)
    gen = SOKEGenerator.build(_config(), tok, retriever)
    rng = random.Random(0)
    gen.network.eval()
    with torch.no_grad():
        before, _ = gen.loss(examples, rng)
    rows = train_baseline(
        gen, examples, BaselineTrainConfig(max_updates=25, batch_size=8, lr_new=3e-3,
                                           progress=False, log_every=5)
    )  # fmt: skip
    gen.network.eval()
    with torch.no_grad():
        after, logs = gen.loss(examples, random.Random(0))
    assert float(after) < 0.7 * float(before)
    assert rows[0]["step"] == 1 and rows[-1]["step"] == 25
    assert {"ce_body", "ce_left_hand", "ce_right_hand"} <= set(logs)


def test_eos_target_follows_the_last_real_token(data) -> None:
    tok, examples, _ = data
    gen = SOKEGenerator.build(_config(), tok)
    net = gen.network
    tokens, lengths = gen.pad([ex.scales[-1] for ex in examples[:4]])
    # the loss covers len + 1 positions per sample: every real token plus one EOS step
    enc = net.backbone.encode([ex.text for ex in examples[:4]])
    _, logs = net(enc, tokens, lengths)
    assert 0.0 <= logs["acc_body"] <= 1.0
    assert net.eos == {p: tok.vocab_sizes[p] for p in net.eos}
    assert net.heads["body"].out_features == tok.vocab_sizes["body"] + 1


def test_step_input_mixes_parts_0_2_0_4_0_4(data) -> None:
    tok, _, _ = data
    net = SOKEGenerator.build(_config(), tok).network
    z = {p: torch.tensor([[3, 5]]) for p in ("body", "left_hand", "right_hand")}
    want = (
        0.2 * net.token_embed["body"](z["body"])
        + 0.4 * net.token_embed["left_hand"](z["left_hand"])
        + 0.4 * net.token_embed["right_hand"](z["right_hand"])
    )
    torch.testing.assert_close(net.mix(z), want)


def test_generate_finite_motion_and_forced_lengths(data) -> None:
    tok, _, retriever = data
    gen = SOKEGenerator.build(_config(), tok, retriever)
    out = gen.generate(["hello friend", "good morning you"], lengths=[3, None])
    assert out[0].length == 3 and out[0].motion.data.shape == (12, 133)
    assert 1 <= out[1].length <= 16 and out[1].scales[0]["body"].shape == (out[1].length,)
    for g in out:
        assert np.all(np.isfinite(g.motion.data)) and g.divisors == (1,)
    assert SEPARATOR in out[0].prompt and out[0].retrieved == ["HELLO"]


def test_retrieval_off_has_no_cues(data) -> None:
    tok, _, retriever = data
    gen = SOKEGenerator.build(_config(retrieval=False), tok, retriever)
    assert gen.prompt("hello friend") == ("hello friend", [])


def test_save_load_round_trip(tmp_path, data) -> None:
    tok, _, retriever = data
    torch.manual_seed(1)
    gen = SOKEGenerator.build(_config(), tok, retriever)
    gen.save(tmp_path / "soke")
    assert checkpoint_kind(tmp_path / "soke") == "soke"
    back = load_generator(tmp_path / "soke")
    assert isinstance(back, SOKEGenerator)
    a = gen.generate(["thank you"])[0]
    b = back.generate(["thank you"])[0]
    assert a.length == b.length and np.array_equal(a.scales[0]["body"], b.scales[0]["body"])
    np.testing.assert_allclose(a.motion.data, b.motion.data, atol=1e-5)


def test_bad_input_raises(tmp_path, data) -> None:
    tok, _, _ = data
    gen = SOKEGenerator.build(_config(), tok)
    with pytest.raises(EmptyTextError):
        gen.generate(["  "])
    with pytest.raises(BaselineInputError, match="lengths\\[0\\]=17"):
        gen.generate(["hello"], lengths=[17])
    with pytest.raises(BaselineInputError, match="ids outside"):
        gen.pad([{"body": np.array([96]), "left_hand": np.array([0]), "right_hand": np.array([0])}])
    with pytest.raises(BaselineConfigError, match="vocab_sizes"):
        SOKEGenerator.build(_config(vocab_sizes={"body": 8, "left_hand": 8, "right_hand": 8}), tok)
    with pytest.raises(BaselineCheckpointError, match="not a baseline checkpoint"):
        load_generator(tmp_path)


def test_an_interrupted_run_resumes_to_the_same_model(data, tmp_path) -> None:
    tok, examples, retriever = data

    def run(max_updates: int, gen=None, resume=None):
        if gen is None:
            torch.manual_seed(0)
            gen = SOKEGenerator.build(_config(), tok, retriever)
        cfg = BaselineTrainConfig(max_updates=max_updates, batch_size=4, lr_new=3e-3,
                                  progress=False, log_every=1)  # fmt: skip
        return gen, train_baseline(gen, examples, cfg, resume_path=resume, ckpt_every=3)

    straight, rows = run(9)
    run(5, resume=tmp_path / "resume.pt")  # stopped after 5 updates
    torch.manual_seed(123)  # a fresh process: nothing carried over but the state file
    again = SOKEGenerator.build(_config(), tok, retriever)
    again, resumed_rows = run(9, gen=again, resume=tmp_path / "resume.pt")
    assert [r["loss"] for r in resumed_rows] == [r["loss"] for r in rows]
    for (name, a), (_, b) in zip(
        straight.network.state_dict().items(), again.network.state_dict().items(), strict=True
    ):
        assert torch.equal(a, b), name
