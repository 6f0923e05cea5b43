"""The pictures are written as PNGs from real inputs (token pyramid, tracking, eval table)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robostar.plots import plot_eval_table, plot_joint_tracking, plot_token_pyramid
from robostar_core.interfaces import UtteranceTokens

PNG = b"\x89PNG\r\n\x1a\n"


def test_plots_write_pngs(tmp_path: Path) -> None:
    vocab = {"body": 96, "left_hand": 192, "right_hand": 192}
    lens = (2, 3, 5, 10)
    toks = {p: np.arange(sum(lens)) % k for p, k in vocab.items()}
    pyr = UtteranceTokens((8, 4, 2, 1), lens, toks, vocab, text="hello")
    assert plot_token_pyramid(pyr, tmp_path / "p.png").read_bytes()[:8] == PNG
    names = ["right_elbow_joint", "right_shoulder_pitch_joint"]
    t = np.linspace(0, 2, 48)
    q = np.stack([np.sin(t), np.cos(t)], 1)
    out = plot_joint_tracking(names, t, q, t + 0.02, q, tmp_path / "t.png")
    assert out.read_bytes()[:8] == PNG
    report = {
        "split": "test",
        "source": "synthsign",
        "n_sequences": 3,
        "gt": {"bleu1": 30.0, "dynamic_degree": 0.8, "magnitude_ratio": 1.0},
        "methods": {
            "a": {"pa_body": 1.0, "bleu1": 10.0, "dynamic_degree": 0.3},
            "b": {"pa_body": 2.0, "bleu1": 12.0, "dynamic_degree": 0.5},
        },
    }
    assert plot_eval_table(report, tmp_path / "e.png").read_bytes()[:8] == PNG


def test_training_curves_png(tmp_path: Path) -> None:
    import json

    from robostar.plots import plot_training_curves

    log = tmp_path / "log.jsonl"
    rows = [{"step": s, "loss": 10 - s / 100, "ce_finest_body": 4.0} for s in range(1, 300, 10)]
    rows += [{"step": s, "eval": {"jpe_body": 5 - s / 100, "jpe_hand": 6, "own_top1": s / 300}}
             for s in (100, 200, 300)]  # fmt: skip
    log.write_text("\n".join(json.dumps(r) for r in rows))
    out = plot_training_curves(log, tmp_path / "curves.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_a_resumed_runs_rows_replace_the_first_runs_rows() -> None:
    from robostar.plots import last_per_step

    first = [{"step": s, "loss": 1.0} for s in range(10, 70, 10)]  # died after step 60
    resumed = [{"step": s, "loss": 2.0} for s in range(50, 90, 10)]  # from the step-40 checkpoint
    rows = last_per_step(first + resumed)
    assert [r["step"] for r in rows] == [10, 20, 30, 40, 50, 60, 70, 80]
    assert [r["loss"] for r in rows] == [1.0] * 4 + [2.0] * 4
