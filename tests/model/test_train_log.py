"""CurveLog (the runs' log.jsonl) and the shared learning-rate schedule."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest

from robostar_training.log import CurveLog
from robostar_training.schedule import lr_factor


def test_curve_log_appends_resumes_and_skips_a_torn_last_line(tmp_path: Path) -> None:
    path = tmp_path / "run" / "log.jsonl"
    log = CurveLog(path)
    log.write({"step": 1, "loss": 2.0})
    log.write({"step": 2, "loss": float("nan")})
    with open(path, "a") as f:
        f.write('{"step": 3, "lo')  # a run killed mid-write
    rows = CurveLog.read(path)
    assert [r["step"] for r in rows] == [1, 2] and math.isnan(rows[1]["loss"])
    resumed = CurveLog(path, resume=True)
    assert [r["step"] for r in resumed.rows] == [1, 2]
    fresh = CurveLog(path)  # a new run in the same folder starts a new curve
    assert fresh.rows == [] and CurveLog.read(path) == []
    memory = CurveLog(None)
    memory.write({"step": 1})
    assert memory.rows == [{"step": 1}]


def test_schedule_warms_up_then_decays_to_the_floor() -> None:
    f = [lr_factor(s, total=100, warmup=10, kind="cosine", min_ratio=0.0) for s in range(120)]
    assert f[0] == pytest.approx(0.1) and f[9] == pytest.approx(1.0)
    assert all(a >= b for a, b in itertools.pairwise(f[9:101]))
    assert f[100] == pytest.approx(0.0, abs=1e-12) and f[119] == f[100]
    assert lr_factor(5, total=100, kind="constant") == 1.0
    with pytest.raises(ValueError, match="unknown lr schedule"):
        lr_factor(0, total=10, kind="step")


def test_resume_state_is_atomic_and_a_bad_file_is_a_named_error(tmp_path: Path) -> None:
    from robostar_training.checkpoint import ResumeError, load_state, save_state

    path = tmp_path / "r" / "resume.pt"
    assert load_state(path) is None  # nothing to resume
    save_state(path, {"step": 3, "rows": [{"loss": 1.0}]})
    assert load_state(path, required=("step",)) == {"step": 3, "rows": [{"loss": 1.0}]}
    assert not path.with_name("resume.pt.tmp").exists()
    with pytest.raises(ResumeError, match="missing \\['optimizer'\\]"):
        load_state(path, required=("step", "optimizer"))
    path.write_bytes(b"not a torch file")
    with pytest.raises(ResumeError, match="cannot resume from"):
        load_state(path)
