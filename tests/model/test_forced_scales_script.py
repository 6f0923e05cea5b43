"""scripts/forced_scales.py: teacher-forced coarse scales, one row per number of them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tests.script_loader import load_script

from ._helpers import tiny_sign_generator, toy_motions


def test_rows_from_nothing_forced_to_the_reconstruction(tmp_path: Path, monkeypatch) -> None:
    mod = load_script("forced_scales")
    gen = tiny_sign_generator(seed=1)
    gen.save(tmp_path / "gen")
    motions = toy_motions(5, seed=3)
    for i, m in enumerate(motions):
        m.name = f"toy_{i}"
    monkeypatch.setattr(mod, "load_split", lambda args, split: motions)
    rc = mod.main(["--checkpoint", str(tmp_path / "gen"), "--synth", "--max-seqs", "5",
                   "--batch", "2", "--json", str(tmp_path / "out.json")])  # fmt: skip
    assert rc == 0
    out = json.loads((tmp_path / "out.json").read_text())
    M = len(gen.config.divisors)
    assert sorted(out["forced_scales"], key=int) == [str(k) for k in range(M + 1)]
    for row in out["forced_scales"].values():
        assert set(row) == set(mod.KEYS) and all(np.isfinite(v) for v in row.values())
    # every scale given: the tokenizer's own decode of the reference tokens
    loaded = type(gen).load(tmp_path / "gen")
    recon = mod.forced_predictions(loaded, motions, M, 2)
    forced = mod.forced_predictions(loaded, motions, M - 1, 2)
    for m, r, f in zip(motions, recon, forced, strict=True):
        tokens, L = loaded.tokenizer.encode(m.data[None], [m.n_frames])
        expect = loaded.tokenizer.decode(tokens, L)[0].numpy()
        np.testing.assert_allclose(r[: m.n_frames], expect[: m.n_frames], atol=1e-5)
        assert f.shape == r.shape  # same length: the reference's L_M
