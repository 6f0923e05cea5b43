"""run_record: the command line a checkpoint was made with, quoted so it can be rerun."""

from __future__ import annotations

import shlex
from pathlib import Path

from robostar_training.provenance import run_record


def test_run_record_quotes_the_command_relative_to_the_working_directory(
    tmp_path: Path, monkeypatch
) -> None:
    script = tmp_path / "scripts" / "train.py"
    script.parent.mkdir()
    script.write_text("")
    monkeypatch.chdir(tmp_path)
    rec = run_record([str(script), "--out", "runs/a b", "--lr", "5e-4"])
    assert shlex.split(rec["command"]) == ["scripts/train.py", "--out", "runs/a b", "--lr", "5e-4"]
    outside = run_record(["/elsewhere/bin/tool.py", "-x"])
    assert outside["command"] == "tool.py -x"  # no machine path leaks into a manifest
    commit = rec["git_commit"]
    assert commit is None or len(commit.removesuffix("+dirty")) == 40
