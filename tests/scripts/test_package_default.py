"""scripts/package_default.py --tokenizer: only a tokenizer with the same tokens is packaged."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from tests.script_loader import load_script


def _script():
    return load_script("package_default")


def _generator(path: Path) -> Path:
    from robostar_generator.model import SignGenerator
    from tests.models import tiny_generator_checkpoint

    tiny_generator_checkpoint(path)
    gen = SignGenerator.load(path)
    gen.provenance = {"data_fingerprint": "synthsign0-test"}
    gen.save(path)
    return path


def _variant(generator: Path, out: Path, module: str) -> Path:
    """The generator's tokenizer with every weight under ``module`` (e.g. 'decoder') moved."""
    from robostar_generator.tokenizer import MotionTokenizer

    tok = MotionTokenizer.load(generator / "tokenizer.pt")
    with torch.no_grad():
        for name, p in tok.named_parameters():
            if f".{module}." in name:
                p.add_(0.05)
    tok.save(out)
    return out


def test_a_decoder_only_variant_is_packaged_with_the_generator(tmp_path: Path) -> None:
    from robostar_generator.model import SignGenerator

    mod = _script()
    gen = _generator(tmp_path / "gen")
    tok = _variant(gen, tmp_path / "tok.pt", "decoder")
    out = tmp_path / "pkg"
    assert mod.main(["--generator", str(gen), "--out", str(out), "--tokenizer", str(tok)]) == 0
    packaged = SignGenerator.load(out / "generator")
    original = SignGenerator.load(gen)
    motion = np.random.default_rng(0).normal(0, 0.3, (1, 40, 133)).astype(np.float32)
    ids_new, _ = packaged.tokenizer.encode(motion)
    ids_old, _ = original.tokenizer.encode(motion)
    for part in ids_old:
        assert torch.equal(ids_new[part], ids_old[part])
    # ... and decodes them with the variant's decoder
    want = torch.load(tok, weights_only=True)["state_dict"]
    got = packaged.tokenizer.state_dict()
    key = next(k for k in want if ".decoder." in k and want[k].is_floating_point())
    torch.testing.assert_close(got[key], want[key].half().float())
    record = json.loads((out / "generator" / "generator.json").read_text())["provenance"]
    assert record["tokenizer_replaced"]["packaged"] == str(tok)


def test_a_tokenizer_with_another_encoder_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    mod = _script()
    gen = _generator(tmp_path / "gen")
    tok = _variant(gen, tmp_path / "tok.pt", "encoder")
    out = tmp_path / "pkg"
    out.mkdir()
    (out / "keep.txt").write_text("an earlier package")
    with pytest.raises(SystemExit, match="does not tokenize as the generator's own"):
        mod.main(["--generator", str(gen), "--out", str(out), "--tokenizer", str(tok)])
    assert (out / "keep.txt").read_text() == "an earlier package"
