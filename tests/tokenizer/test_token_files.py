from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from robostar_generator.tokenizer import CheckpointError, ShapeError, build_pyramid
from robostar_generator.tokenizer.model import MotionTokenizer
from robostar_generator.tokenizer.token_files import (
    read_token_file,
    tokenize_motions,
    write_token_file,
)

from .conftest import pad_batch, procedural_motions


def test_tokenize_write_read_round_trip(tiny_tokenizer: MotionTokenizer, tmp_path: Path) -> None:
    motions = procedural_motions(5, seed=30, t_min=3, t_max=45)
    scales = tokenize_motions(tiny_tokenizer, motions, batch_size=2)
    assert len(scales) == 5
    # equals encoding the whole set as one batch
    data, lengths = pad_batch(motions)
    tokens, L = tiny_tokenizer.encode(data, lengths)
    pyr = build_pyramid(tokens, L, tiny_tokenizer.quantizers)
    for i in range(5):
        for m, sc in enumerate(pyr.sample(i)):
            for p, t in sc.items():
                np.testing.assert_array_equal(scales[i][m][p], t.numpy())
    path = write_token_file(
        tmp_path / "val.npz",
        scales,
        divisors=(8, 4, 2, 1),
        names=[f"n{i}" for i in range(5)],
        texts=[f"text {i}" for i in range(5)],
        frames=[m.shape[0] for m in motions],
        fps=24.0,
        vocab_sizes=tiny_tokenizer.vocab_sizes,
        tokenizer_sha256="ab" * 32,
    )
    back = read_token_file(path)
    assert len(back) == 5 and back.divisors == (8, 4, 2, 1)
    assert back.texts[3] == "text 3" and back.tokenizer_sha256 == "ab" * 32
    assert back.vocab_sizes == {"body": 96, "left_hand": 192, "right_hand": 192}
    np.testing.assert_array_equal(back.frames, [m.shape[0] for m in motions])
    for i in range(5):
        for m in range(4):
            for p in scales[i][m]:
                np.testing.assert_array_equal(back.scales[i][m][p], scales[i][m][p])
    # the finest scale decodes back to the tokenizer's own reconstruction
    fine = {p: torch.as_tensor(back.scales[0][-1][p])[None] for p in back.vocab_sizes}
    assert tiny_tokenizer.decode(fine).shape == (1, 4 * len(fine["body"][0]), 133)


def test_token_file_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"junk")
    with pytest.raises(CheckpointError, match=r"bad\.npz"):
        read_token_file(bad)
    seq = [{"body": np.zeros(2), "left_hand": np.zeros(2), "right_hand": np.zeros(3)}]
    with pytest.raises(ShapeError, match="differ"):
        write_token_file(
            tmp_path / "x.npz",
            [seq],
            divisors=(1,),
            names=["a"],
            texts=["a"],
            frames=[8],
            fps=24.0,
            vocab_sizes={"body": 96, "left_hand": 192, "right_hand": 192},
            tokenizer_sha256="",
        )
