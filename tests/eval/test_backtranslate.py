"""Back-translator: features, BLEU, text side, and a tiny end-to-end training."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from robostar_eval.backtranslate import BackTranslator, collate_features
from robostar_eval.backtranslator import BackTranslatorConfig
from robostar_eval.bleu import corpus_bleu, resample_to_length
from robostar_eval.bt_features import chunk_statistics, extract_features
from robostar_eval.exceptions import CheckpointError, InvalidInputError, MismatchError
from robostar_eval.text import build_word_tokenizer, content_vocabulary, content_words
from robostar_generator.tokenizer import MotionTokenizer, TokenizerConfig
from robostar_training.backtranslator import BTTrainConfig, train_backtranslator

SENTENCES = (
    "the boy reads a book",
    "my mother cooks dinner",
    "we play football today",
    "she drinks cold water",
)


def _toy_pairs(n: int, seed: int) -> list[tuple[np.ndarray, str]]:
    """Sentence k <-> a distinct oscillating group of dimensions (plus noise)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        k = i % len(SENTENCES)
        T = int(rng.integers(24, 48))
        t = np.arange(T)[:, None] / 24.0
        x = 0.02 * rng.normal(size=(T, 133))
        x[:, 30 * k : 30 * k + 30] += 0.8 * np.sin(2 * np.pi * (0.5 + 0.3 * k) * t + rng.uniform())
        out.append((x.astype(np.float32), SENTENCES[k]))
    return out


@pytest.fixture(scope="module")
def tokenizer() -> MotionTokenizer:
    torch.manual_seed(0)
    return MotionTokenizer(TokenizerConfig(width=16, latent_dim=16, depth=1)).eval()


@pytest.fixture(scope="module")
def trained(tokenizer, tmp_path_factory):
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        cfg = BackTranslatorConfig(
            d_model=32, d_ff=64, d_kv=8, num_heads=4, num_layers=1, code_dim=8, max_new_tokens=8
        )
        tc = BTTrainConfig(epochs=12, batch_size=16, lr=3e-3, warmup_updates=5, progress=False)
        out = tmp_path_factory.mktemp("bt")
        res = train_backtranslator(
            _toy_pairs(48, 0), _toy_pairs(16, 1), tokenizer=tokenizer, config=cfg,
            train_config=tc, out_dir=out,
        )  # fmt: skip
        yield res, out
    finally:
        torch.set_num_threads(threads)


def test_chunk_statistics_hand_computed() -> None:
    x = torch.arange(8.0).reshape(1, 8, 1).expand(1, 8, 133)  # ramp 0..7
    s = chunk_statistics(x, 4)
    assert s.shape == (1, 2, 399)
    np.testing.assert_allclose(s[0, :, 0], [1.5, 5.5])  # means
    np.testing.assert_allclose(s[0, :, 133], [3.0, 3.0])  # end - start
    np.testing.assert_allclose(s[0, :, 266], [np.sqrt(1.25)] * 2)  # population std


def test_features_follow_the_tokenizer_lengths(tokenizer) -> None:
    motions = [np.zeros((9, 133), np.float32), np.ones((4, 133), np.float32)]
    feats = extract_features(tokenizer, motions)
    assert [f.length for f in feats] == [3, 1]  # ceil(T / 4)
    codes, _ = tokenizer.encode(np.stack([motions[0]]), [9])
    np.testing.assert_array_equal(feats[0].codes["body"], codes["body"][0].numpy())
    np.testing.assert_allclose(feats[1].stats[0, 266:], 0.0, atol=1e-6)  # constant chunk: std 0
    _, s, m = collate_features(feats)
    assert s.shape == (2, 3, 399) and m.tolist() == [[True] * 3, [True, False, False]]
    with pytest.raises(InvalidInputError, match=r"motion 0 must be \(T>0, 133\)"):
        extract_features(tokenizer, [np.zeros((5, 130))])


def test_resample_to_length() -> None:
    x = np.linspace(0, 1, 11)[:, None] * np.ones((1, 3))
    y = resample_to_length(x, 21)
    assert y.shape == (21, 3)
    np.testing.assert_allclose(y[:, 0], np.linspace(0, 1, 21))  # a ramp stays a ramp
    np.testing.assert_allclose(resample_to_length(x[:1], 4), np.zeros((4, 3)))
    with pytest.raises(InvalidInputError, match="target length"):
        resample_to_length(x, 0)


def test_corpus_bleu() -> None:
    refs = ["the cat sat on the mat", "a dog runs in the park"]
    assert corpus_bleu(refs, refs) == pytest.approx({f"bleu{n}": 100.0 for n in range(1, 5)})
    b = corpus_bleu(["the cat sat on a rug", "a dog walks in the park"], refs)
    assert 0 < b["bleu4"] < b["bleu3"] < b["bleu2"] < b["bleu1"] < 100
    with pytest.raises(MismatchError, match="1 hypotheses but 2"):
        corpus_bleu(["x"], refs)


def test_text_side() -> None:
    assert content_words("The cat sat on the mat, didn't it?") == ["cat", "sat", "mat", "didn't"]
    assert content_vocabulary(["the cat", "a cat and a dog"]) == ["cat", "dog"]
    tok = build_word_tokenizer(["The cat sat.", "Hello, world!"])
    ids = tok(["The cat sat."])["input_ids"][0]
    assert ids[-1] == tok.eos_token_id and tok.pad_token_id == 0
    assert tok.decode(ids, skip_special_tokens=True) == "The cat sat ."


def test_the_curve_has_one_row_per_epoch(trained) -> None:
    from robostar_training.log import CurveLog

    res, out = trained
    rows = CurveLog.read(out / "log.jsonl")
    assert [r["epoch"] for r in rows] == [h["epoch"] for h in res.history]
    assert all("bleu4" in r and "loss" in r for r in rows)


def test_training_losses_are_all_active(trained) -> None:
    res, _ = trained
    first = res.history[0]
    for k in ("ce", "ctc", "sem", "mfsq"):
        assert np.isfinite(first[k]) and first[k] > 0, k
    assert res.history[-1]["ce"] < first["ce"]


def test_matched_pairs_score_far_above_shuffled(trained) -> None:
    res, _ = trained
    test = _toy_pairs(16, 2)
    refs = [t for _, t in test]
    bleu, hyps = res.backtranslator.bleu([m for m, _ in test], refs)
    shuffled = corpus_bleu(hyps, refs[1:] + refs[:1])  # every text paired with another motion
    assert bleu["bleu1"] > 30
    assert bleu["bleu1"] > shuffled["bleu1"] + 15


def test_checkpoint_round_trip_is_frozen_and_identical(trained) -> None:
    res, out = trained
    assert (out / "best" / "backtranslator.pt").is_file() and (out / "last").is_dir()
    loaded = BackTranslator.load(out / "best")
    assert not any(p.requires_grad for p in loaded.model.parameters())
    motions = [m for m, _ in _toy_pairs(6, 3)]
    assert loaded.translate(motions) == res.backtranslator.translate(motions)
    assert loaded.extra["best_epoch"] == res.best_epoch


def test_generated_motions_are_resampled_to_the_reference_length(trained) -> None:
    bt = trained[0].backtranslator
    m, _ = _toy_pairs(1, 4)[0]
    slow = resample_to_length(m, 2 * len(m))
    assert bt.translate([slow], lengths=[len(m)]) == bt.translate(
        [resample_to_length(slow, len(m))]
    )
    with pytest.raises(MismatchError):
        bt.translate([m], lengths=[1, 2])


def test_load_rejects_a_missing_checkpoint(tmp_path) -> None:
    with pytest.raises(CheckpointError, match="no back-translator checkpoint"):
        BackTranslator.load(tmp_path)


def test_pretrained_backbone_from_a_local_directory(tmp_path, tokenizer) -> None:
    from transformers import ByT5Tokenizer, T5Config, T5ForConditionalGeneration

    from robostar_eval.backtranslator import HybridFSQT5

    torch.manual_seed(0)
    t5c = T5Config(
        vocab_size=384, d_model=16, d_ff=32, d_kv=4, num_heads=2, num_layers=1,
        decoder_start_token_id=0, pad_token_id=0, eos_token_id=1,
    )  # fmt: skip
    T5ForConditionalGeneration(t5c).save_pretrained(tmp_path / "t5")
    ByT5Tokenizer().save_pretrained(tmp_path / "t5")
    cfg = BackTranslatorConfig(pretrained=str(tmp_path / "t5"), code_dim=4, max_new_tokens=3)
    cfg.vocab_sizes = dict(tokenizer.vocab_sizes)
    model = HybridFSQT5(cfg, text_vocab=384, pad_id=0, eos_id=1)
    assert model.t5.config.d_model == 16  # the checkpoint's size, not the config default
    feats = extract_features(tokenizer, [m for m, _ in _toy_pairs(2, 5)])
    codes, stats, mask = collate_features(feats)
    labels = torch.tensor([[5, 6, 1], [7, 1, -100]])
    losses = model(codes, stats, mask, labels)
    assert torch.isfinite(losses["loss"]) and losses["ctc"] == 0  # no CTC targets given
    assert model.generate(codes, stats, mask).shape[0] == 2


def test_a_killed_run_resumes_to_the_same_history(tokenizer, tmp_path, monkeypatch) -> None:
    from robostar_training import backtranslator as bt_mod

    cfg = BackTranslatorConfig(
        d_model=32, d_ff=64, d_kv=8, num_heads=4, num_layers=1, code_dim=8, max_new_tokens=8
    )
    tc = BTTrainConfig(epochs=4, batch_size=16, lr=3e-3, warmup_updates=5, progress=False)
    pairs = (_toy_pairs(32, 0), _toy_pairs(8, 1))

    def train(out):
        torch.manual_seed(0)
        return train_backtranslator(
            *pairs, tokenizer=tokenizer, config=cfg, train_config=tc, out_dir=out
        )

    straight = train(tmp_path / "straight")
    real_save, saves = bt_mod.save_state, []

    def killed_after_two_epochs(path, state):
        real_save(path, state)
        saves.append(state["epoch"])
        if len(saves) == 2:
            raise KeyboardInterrupt  # the process dies right after epoch 1 was saved

    monkeypatch.setattr(bt_mod, "save_state", killed_after_two_epochs)
    with pytest.raises(KeyboardInterrupt):
        train(tmp_path / "killed")
    trained_now: list[int] = []

    def counting(path, state):
        real_save(path, state)
        trained_now.append(state["epoch"])

    monkeypatch.setattr(bt_mod, "save_state", counting)
    resumed = train(tmp_path / "killed")
    assert trained_now == [2, 3]  # only the epochs the killed run had not finished
    assert [h["epoch"] for h in resumed.history] == [0, 1, 2, 3]
    assert [h["loss"] for h in resumed.history] == [h["loss"] for h in straight.history]
    assert [h["bleu4"] for h in resumed.history] == [h["bleu4"] for h in straight.history]
