"""Guidance tuning on validation: the search scores every candidate, picks the lowest
DTW-JPE, and the script stores it in the checkpoint (never tuning on test)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robostar_generator.model import Sampling, SignGenerator
from robostar_training import generation_scores, tune_guidance

from ._helpers import tiny_sign_generator

ROOT = Path(__file__).resolve().parents[2]


def test_tune_guidance_scores_every_scale_and_picks_the_lowest_cost() -> None:
    gen = tiny_sign_generator(seed=3)
    texts = ["hello there", "good morning friend", "where is the library"]
    rng = np.random.default_rng(0)
    refs = [rng.normal(0, 0.1, (24, 133)).astype(np.float32) for _ in texts]
    search = tune_guidance(gen, texts, refs, [1.0, 2.0, 4.0])
    assert [r["guidance"] for r in search.rows] == [1.0, 2.0, 4.0]
    costs = {r["guidance"]: r["jpe_body"] + r["jpe_hand"] for r in search.rows}
    assert search.best == min(costs, key=costs.get)
    # the greedy row is exactly what generation_scores gives for plain argmax decoding
    preds = [g.motion.data for g in gen.generate(texts, sampling=Sampling())]
    plain = generation_scores(preds, refs)
    assert search.rows[0]["jpe_body"] == pytest.approx(plain["jpe_body"])
    assert 0.0 <= search.rows[0]["own_top1"] <= 1.0
    with pytest.raises(ValueError, match="references"):
        tune_guidance(gen, texts, refs[:2], [1.0])


def _script(*args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(ROOT / "scripts" / "tune_sampling.py"), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT)


def test_tune_sampling_script_writes_the_best_scale(tmp_path) -> None:
    gen = tiny_sign_generator(seed=3)
    gen.objective.uncond_prob = 0.1  # as if trained with prompt dropout
    gen.save(tmp_path / "gen")
    args = [str(tmp_path / "gen"), "--synth-cache", str(tmp_path / "cache"), "--n", "3",
            "--corpus-sentences", "120"]  # fmt: skip
    refused = _script(*args, "--split", "test")
    assert refused.returncode == 2 and "test split" in refused.stderr  # never on test
    run = _script(*args, "--guidance", "1", "2.5", "--write")
    assert run.returncode == 0, run.stderr[-2000:]
    assert json.loads(run.stdout)["n"] == 3
    meta = json.loads((tmp_path / "gen" / "generator.json").read_text())
    search = meta["provenance"]["sampling_search"]
    assert search["split"] == "val" and len(search["rows"]) == 2
    assert search["data_fingerprint"].startswith("synthsign")
    assert SignGenerator.load(tmp_path / "gen").sampling.guidance == search["best"]
