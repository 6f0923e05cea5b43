"""robostar.train_generator's retrieval source: a dictionary folder for any corpus."""

from __future__ import annotations

import argparse
import importlib
from pathlib import Path

import numpy as np

from robostar_core.motion import Motion
from robostar_data.dictionary import write_dictionary

from ._helpers import tiny_sign_generator


def _script():
    return importlib.import_module("robostar.train_generator")


def _args(**kw) -> argparse.Namespace:
    base = dict(no_retrieval=False, dictionary=None, source="how2sign", trim_prototypes=None,
                retrieval_k=3, retrieval_tokens=10, n_sentences=None, cache_dir=None,
                seed_corpus=0)  # fmt: skip
    return argparse.Namespace(**(base | kw))


def test_how2sign_cues_come_from_the_dictionary_folder(tmp_path: Path) -> None:
    mod = _script()
    rng = np.random.default_rng(0)
    clips = {w: [Motion(rng.normal(0, 0.3, (32, 133)).astype(np.float32), fps=24.0)]
             for w in ("library", "coffee")}  # fmt: skip
    root = write_dictionary(tmp_path / "dict", clips)
    (root / "broken").mkdir()
    (root / "broken" / "000.npz").write_bytes(b"not a clip")  # skipped, reported
    tok = tiny_sign_generator().tokenizer
    retriever = mod.build_retriever(_args(dictionary=root), tok)
    words = [s.word for s in retriever.retrieve("where is the library") if not s.spelled]
    assert words == ["LIBRARY"]
    assert mod.build_retriever(_args(), tok) is None  # How2Sign without a dictionary: no cues
    assert mod.build_retriever(_args(dictionary=root, no_retrieval=True), tok) is None


def test_init_from_copies_the_start_weights_and_refuses_another_architecture(
    tmp_path: Path,
) -> None:
    import pytest
    import torch

    mod = _script()
    start = tiny_sign_generator(seed=1)
    start.provenance = {"data_fingerprint": "synthsign0-test"}
    start.save(tmp_path / "start")
    fresh = tiny_sign_generator(seed=2)
    assert not torch.equal(
        fresh.network.state_dict()["heads.body.weight"],
        start.network.state_dict()["heads.body.weight"],
    )
    record = mod.warm_start(fresh, tmp_path / "start")
    for k, v in start.network.state_dict().items():
        torch.testing.assert_close(fresh.network.state_dict()[k], v, rtol=0, atol=0)
    assert record["path"] == str(tmp_path / "start")
    assert record["provenance"]["data_fingerprint"] == "synthsign0-test"
    assert len(record["weights_sha256"]) == 64
    wider = tiny_sign_generator(seed=2, d_model=48)
    with pytest.raises(SystemExit, match="not this architecture"):
        mod.warm_start(wider, tmp_path / "start")
