"""Table layout (GT row, best bold / second underlined) and the evaluation suite."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.motion.motion import Motion
from robostar_eval.exceptions import CheckpointError, InvalidInputError, MismatchError
from robostar_eval.report import Column, markdown_table
from robostar_eval.suite import EvalSuite, load_predictions
from tests.eval._motions import motion_set


def test_markdown_ranks_methods_not_gt() -> None:
    rows = {
        "A": {"pa_body": 3.0, "bleu1": 10.0, "dynamic_degree": 0.5},
        "B": {"pa_body": 1.0, "bleu1": 20.0, "dynamic_degree": 0.9},
        "C": {"pa_body": 2.0, "bleu1": 5.0, "dynamic_degree": 0.78},
    }
    gt = {"bleu1": 30.0, "dynamic_degree": 0.8}
    lines = markdown_table(rows, gt=gt).splitlines()
    assert lines[0].split("|")[2].strip() == "DTW-PA-JPE Body ↓"
    assert lines[2].startswith("| GT | -- | 30.00 | 0.800 |")  # GT never bold
    a, b, c = lines[3], lines[4], lines[5]
    assert "**1.00**" in b and "<u>2.00</u>" in c and "3.00 |" in a  # lower is better
    assert "**20.00**" in b and "<u>10.00</u>" in a  # higher is better
    assert "**0.780**" in c and "<u>0.900</u>" in b  # closest to 0.8
    assert "pa_hand" not in markdown_table(rows) and "Hand" not in lines[0]


def test_markdown_extra_columns_and_missing_values() -> None:
    rows = {"A": {"pa_body": 1.0, "track_err": 0.2}, "B": {"pa_body": 2.0}}
    t = markdown_table(rows, extra=(Column("track_err", "Tracking [rad]", "min"),))
    assert "Tracking [rad]" in t and "| B | <u>2.00</u> | -- |" in t


def _split(seed: int, n: int) -> list[Motion]:
    return [
        Motion(x, fps=24.0, text=f"sentence {i}", name=f"s{i:02d}")
        for i, x in enumerate(motion_set(seed, n, 20, 40))
    ]


def test_suite_scores_gt_perfectly_and_caches(tmp_path) -> None:
    gt = _split(30, 5)
    suite = EvalSuite(gt, stats_motions=[m.data for m in _split(31, 5)], cache_dir=tmp_path)
    row, details = suite.score([m.data for m in gt])
    for k in ("pa_body", "pa_hand", "jpe_body", "jpe_hand"):
        assert row[k] == pytest.approx(0.0, abs=1e-4)
    assert row["magnitude_ratio"] == pytest.approx(1.0)
    assert suite.gt_row()["freeze_tail"] == row["freeze_tail"]
    assert len(details["geometry_per_sequence"]["pa/body"]) == 5
    cached = sorted(p.name.split("_")[0] for p in tmp_path.iterdir())
    assert cached == ["dynamics", "gt"]
    again = EvalSuite(gt, stats_motions=[m.data for m in _split(31, 5)], cache_dir=tmp_path)
    np.testing.assert_array_equal(again.gt_joints[2].left_hand, suite.gt_joints[2].left_hand)
    assert again.reference.tau == suite.reference.tau
    worse, _ = suite.score([m.data[::-1].copy() for m in gt])  # time-reversed predictions
    assert worse["jpe_body"] > 0.01 and worse["magnitude_ratio"] == pytest.approx(1.0)


def test_suite_rejects_bad_predictions() -> None:
    gt = _split(32, 3)
    suite = EvalSuite(gt)
    with pytest.raises(MismatchError, match="2 predictions for 3"):
        suite.score([m.data for m in gt[:2]])
    bad = [m.data for m in gt]
    bad[1] = np.full_like(bad[1], np.nan)
    with pytest.raises(InvalidInputError, match="'s01' holds NaN"):
        suite.score(bad)


def test_load_predictions_folder_and_file(tmp_path) -> None:
    gt = _split(33, 3)
    folder = tmp_path / "preds"
    folder.mkdir()
    for m in gt:
        np.savez(folder / f"{m.name}.npz", motion=m.data)
    names = [m.name for m in gt]
    got = load_predictions(folder, names)
    np.testing.assert_array_equal(got[1], gt[1].data)
    np.savez(tmp_path / "all.npz", **{m.name: m.data for m in gt})
    np.testing.assert_array_equal(load_predictions(tmp_path / "all.npz", names)[2], gt[2].data)
    with pytest.raises(MismatchError, match="1 predictions missing"):
        load_predictions(folder, [*names, "nope"])
    with pytest.raises(CheckpointError, match="no predictions"):
        load_predictions(tmp_path / "absent", names)
