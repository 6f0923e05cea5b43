from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from robostar_generator.tokenizer import (
    CheckpointError,
    EmptyBatchError,
    NonFiniteInputError,
    ShapeError,
    TokenIndexError,
)
from robostar_generator.tokenizer.config import TokenizerConfig
from robostar_generator.tokenizer.model import MotionTokenizer, sha256_file, token_lengths

from .conftest import TINY, pad_batch, procedural_motions


def test_paper_preset_and_vocab() -> None:
    cfg = TokenizerConfig.paper()
    assert (cfg.width, cfg.latent_dim, cfg.depth, cfg.factor) == (512, 512, 3, 4)
    tok = MotionTokenizer(TokenizerConfig(**TINY))
    assert tok.vocab_sizes == {"body": 96, "left_hand": 192, "right_hand": 192}
    vq = MotionTokenizer(TokenizerConfig(**TINY, quantizer="vq"))
    assert vq.vocab_sizes == {"body": 96, "left_hand": 192, "right_hand": 192}


def test_encode_decode_shapes_and_ranges(tiny_tokenizer: MotionTokenizer) -> None:
    data, lengths = pad_batch(procedural_motions(3, seed=2, t_min=5, t_max=30))
    tokens, L = tiny_tokenizer.encode(data, lengths)
    assert torch.equal(L, token_lengths(torch.as_tensor(lengths)))
    assert torch.equal(L, torch.as_tensor(-(-lengths // 4)))
    for p, K in tiny_tokenizer.vocab_sizes.items():
        assert tokens[p].shape == (3, int(L.max())) and tokens[p].dtype == torch.long
        assert tokens[p].min() >= 0 and tokens[p].max() < K
        for b in range(3):
            assert (tokens[p][b, int(L[b]) :] == 0).all()
    out = tiny_tokenizer.decode(tokens, L)
    assert out.shape == (3, 4 * int(L.max()), 133)
    for b in range(3):
        assert (out[b, 4 * int(L[b]) :] == 0).all()
        assert (out[b, : 4 * int(L[b])] != 0).any(-1).all()


def test_padded_batch_equals_per_sample(tiny_tokenizer: MotionTokenizer) -> None:
    motions = procedural_motions(3, seed=3, t_min=6, t_max=37)
    data, lengths = pad_batch(motions)
    data[0, lengths[0] :] = np.nan  # padding content must not matter
    tokens, L = tiny_tokenizer.encode(data, lengths)
    batch_out = tiny_tokenizer.decode(tokens, L)
    for b, m in enumerate(motions):
        t1, l1 = tiny_tokenizer.encode(m[None])
        assert int(l1[0]) == int(L[b])
        n = int(L[b])
        for p in t1:
            assert torch.equal(t1[p][0], tokens[p][b, :n])
        single = tiny_tokenizer.decode(t1)
        assert torch.allclose(single[0], batch_out[b, : 4 * n], atol=1e-5)


@pytest.mark.parametrize("T", [1, 2, 3, 4, 5])
def test_short_sequences_are_padded_to_one_token(tiny_tokenizer: MotionTokenizer, T: int) -> None:
    data = procedural_motions(1, seed=4, t_min=T, t_max=T)[0][None]
    tokens, L = tiny_tokenizer.encode(data)
    assert int(L[0]) == -(-T // 4)
    # frames past T repeat the last frame: identical to encoding the explicitly padded clip
    padded = np.concatenate([data, np.repeat(data[:, -1:], 4 * int(L[0]) - T, axis=1)], axis=1)
    tokens2, _ = tiny_tokenizer.encode(padded)
    for p in tokens:
        assert torch.equal(tokens[p], tokens2[p])
    assert tiny_tokenizer.decode(tokens).shape == (1, 4 * int(L[0]), 133)


def test_bad_inputs(tiny_tokenizer: MotionTokenizer) -> None:
    data, lengths = pad_batch(procedural_motions(2, seed=5))
    with pytest.raises(ShapeError, match="133"):
        tiny_tokenizer.encode(data[..., :100], lengths)
    with pytest.raises(ShapeError, match=r"\(B, T, 133\)"):
        tiny_tokenizer.encode(data[0], None)
    with pytest.raises(EmptyBatchError, match="all-padding"):
        tiny_tokenizer.encode(data, [lengths[0], 0])
    with pytest.raises(EmptyBatchError, match="all-padding"):
        tiny_tokenizer.encode(data, [0, 0])
    with pytest.raises(EmptyBatchError):
        tiny_tokenizer.encode(np.zeros((0, 10, 133)))
    with pytest.raises(ShapeError, match="exceeds"):
        tiny_tokenizer.encode(data, [lengths[0], data.shape[1] + 1])
    bad = data.copy()
    bad[1, 2, 7] = np.nan
    with pytest.raises(NonFiniteInputError, match="sample 1"):
        tiny_tokenizer.encode(bad, lengths)


def test_decode_rejects_out_of_vocab(tiny_tokenizer: MotionTokenizer) -> None:
    tokens = {p: torch.zeros(2, 5, dtype=torch.long) for p in ("body", "left_hand", "right_hand")}
    tokens["body"][1, 3] = 96
    with pytest.raises(TokenIndexError, match="96"):
        tiny_tokenizer.decode(tokens)
    tiny_tokenizer.decode(tokens, [5, 3])  # out-of-vocab id in padding is ignored
    tokens["left_hand"][0, 0] = -1
    with pytest.raises(TokenIndexError, match="-1"):
        tiny_tokenizer.decode(tokens, [5, 3])
    with pytest.raises(ShapeError, match="right_hand"):
        tiny_tokenizer.decode({"body": tokens["body"], "left_hand": tokens["body"]})
    with pytest.raises(ShapeError, match="shape"):
        tiny_tokenizer.decode({**tokens, "right_hand": torch.zeros(2, 4, dtype=torch.long)})
    with pytest.raises(ShapeError, match="token lengths"):
        tiny_tokenizer.decode(tokens, [6, 1])


def test_save_load_round_trip(tiny_tokenizer: MotionTokenizer, tmp_path: Path) -> None:
    path = tmp_path / "tok.pt"
    digest = tiny_tokenizer.save(path, extra={"note": "test"})
    assert digest == sha256_file(path) and len(digest) == 64
    loaded = MotionTokenizer.load(path)
    assert loaded.config == tiny_tokenizer.config
    np.testing.assert_array_equal(loaded.normalizer.mean, tiny_tokenizer.normalizer.mean)
    np.testing.assert_array_equal(loaded.normalizer.std, tiny_tokenizer.normalizer.std)
    data, lengths = pad_batch(procedural_motions(2, seed=6))
    a, _ = tiny_tokenizer.encode(data, lengths)
    b, _ = loaded.encode(data, lengths)
    for p in a:
        assert torch.equal(a[p], b[p])
    assert torch.equal(tiny_tokenizer.decode(a), loaded.decode(b))


def test_load_bad_checkpoints(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="does not exist"):
        MotionTokenizer.load(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot read"):
        MotionTokenizer.load(junk)
    other = tmp_path / "other.pt"
    torch.save({"format": "something-else"}, other)
    with pytest.raises(CheckpointError, match="something-else"):
        MotionTokenizer.load(other)


def test_normalizer_is_applied(tiny_tokenizer: MotionTokenizer) -> None:
    data, lengths = pad_batch(procedural_motions(2, seed=7))
    x, frame_mask, loss_mask, _ = tiny_tokenizer.prepare(data, lengths)
    nz = tiny_tokenizer.normalizer
    b = 1
    n = int(lengths[b])
    np.testing.assert_allclose(x[b, :n].numpy(), nz.apply(data[b, :n]), atol=1e-5)
    assert int(loss_mask[b].sum()) == n and int(frame_mask[b].sum()) == 4 * -(-n // 4)


def test_the_loss_weights_are_saved_apart_and_a_legacy_checkpoint_loads_unchanged(
    tmp_path,
) -> None:
    """The payload keeps the architecture in "config" and the loss weights in "objective";
    one written before the split (weights inside "config", as the embedded default's) loads
    with the same weights and tokenizes the same."""
    from robostar_generator.tokenizer import TokenizerObjective

    tok = MotionTokenizer(TokenizerConfig(**TINY), objective=TokenizerObjective(hold_weight=0.5))
    tok.eval()
    path = tmp_path / "tok.pt"
    tok.save(path)
    payload = torch.load(path, weights_only=True)
    assert "hold_weight" not in payload["config"] and payload["objective"]["hold_weight"] == 0.5
    payload["config"] = {**payload["config"], **payload.pop("objective")}  # the old layout
    torch.save(payload, tmp_path / "legacy.pt")
    old = MotionTokenizer.load(tmp_path / "legacy.pt")
    assert old.objective == tok.objective and old.config == tok.config
    x = torch.randn(2, 32, 133)
    lengths = torch.tensor([32, 20])
    ids_new, _ = tok.encode(x, lengths)
    ids_old, _ = old.encode(x, lengths)
    assert all(torch.equal(ids_new[p], ids_old[p]) for p in ids_new)
