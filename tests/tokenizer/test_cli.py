from __future__ import annotations

import json
from pathlib import Path

import pytest

from robostar_generator.tokenizer import MotionTokenizer
from robostar_generator.tokenizer.token_files import read_token_file
from tests.script_loader import load_script as _script


@pytest.mark.slow
def test_train_then_tokenize_synthsign(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """End to end on a tiny SynthSign corpus: train 2 steps, then write token files."""
    corpus = ["--n-sentences", "40", "--cache-dir", ""]
    out = tmp_path / "tok"
    rc = _script("train_tokenizer").main(
        ["--out", str(out), *corpus, "--width", "8", "--latent-dim", "8", "--depth", "1",
         "--max-updates", "2", "--batch-size", "4", "--threads", "1"]
    )  # fmt: skip
    assert rc == 0 and (out / "best.pt").is_file() and (out / "history.json").is_file()
    tok = MotionTokenizer.load(out / "best.pt")
    assert tok.config.width == 8 and tok.config.extra["source"] == "synthsign"
    capsys.readouterr()
    rc = _script("tokenize_dataset").main(
        ["--tokenizer", str(out / "best.pt"), "--out", str(tmp_path / "tokens"), *corpus,
         "--splits", "train"]
    )  # fmt: skip
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    tf = read_token_file(tmp_path / "tokens" / "train.npz")
    assert len(tf) == summary["splits"]["train"]["sequences"] > 0
    assert tf.tokenizer_sha256 == summary["sha256"]
    for seq, frames in zip(tf.scales, tf.frames, strict=True):
        assert len(seq) == 4 and len(seq[-1]["body"]) == -(-int(frames) // 4)
