"""The robostar command: generate -> retarget -> simulate -> export on a small real model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robostar.cli import main, read_motion
from tests.models import tiny_generator_checkpoint, tiny_generator_with_dictionary


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@pytest.mark.slow
def test_everyday_jobs_chain(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ckpt = tiny_generator_checkpoint(tmp_path / "gen")
    g = run(
        capsys,
        "generate",
        "where is the library",
        "--checkpoint",
        str(ckpt),
        "--length",
        "6",
        "--out",
        str(tmp_path / "m.npz"),
    )
    assert g["scale_lengths"] == [1, 2, 3, 6] and g["frames"] == 24
    motion = read_motion(tmp_path / "m.npz")
    assert motion.data.shape == (24, 133) and motion.text == "where is the library"
    assert g["sampling"]["guidance"] == 1.0  # the checkpoint's default: greedy argmax
    out = str(tmp_path / "g.npz")
    guided = run(capsys, "generate", "where is the library", "--checkpoint", str(ckpt),
                 "--length", "6", "--guidance", "2.5", "--out", out)  # fmt: skip
    assert guided["sampling"]["guidance"] == 2.5 and guided["frames"] == 24

    r = run(capsys, "retarget", str(tmp_path / "m.npz"), "--out", str(tmp_path / "j.csv"))
    assert r["frames"] == 24 and r["joints"] == 57
    s = run(capsys, "simulate", str(tmp_path / "j.csv"))
    assert s["frames"] == 24 and np.isfinite(s["metrics"]["joint_mae_deg"])

    e = run(
        capsys,
        "export",
        str(tmp_path / "m.npz"),
        "--pose",
        str(tmp_path / "m.pose"),
        "--smplx",
        str(tmp_path / "s.npz"),
    )
    assert Path(e["pose"]).stat().st_size > 0 and Path(e["smplx"]).is_file()


def test_generate_fingerspells_words_the_dictionary_lacks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from robostar_core.motion.fingerspelling import read_letters

    ckpt = tiny_generator_with_dictionary(tmp_path / "gen", ("MY", "NAME"))
    out = tmp_path / "m.npz"
    g = run(capsys, "generate", "My name is Zoe", "--checkpoint", str(ckpt), "--out", str(out))
    assert g["model_text"] == "My name is" and g["text"] == "My name is Zoe"
    [spelled] = g["fingerspelled"]
    assert spelled["word"] == "Zoe" and spelled["letters"] == "ZOE"
    a, b = spelled["frames"]
    motion = read_motion(out)
    assert len(motion.data) == g["frames"] and read_letters(motion.data[a:b]) == ["Z", "O", "E"]
    off = run(capsys, "generate", "My name is Zoe", "--checkpoint", str(ckpt),
              "--no-fingerspell", "--out", str(out))  # fmt: skip
    assert off["fingerspelled"] == [] and off["model_text"] == "My name is Zoe"
    cue_free = run(capsys, "generate", "My name is Zoe", "--checkpoint", str(ckpt),
                   "--no-retrieval", "--out", str(out))  # fmt: skip
    assert [s["word"] for s in cue_free["fingerspelled"]] == ["Zoe"]  # the dictionary still counts


def test_bad_motion_file_is_a_clear_error(tmp_path: Path) -> None:
    np.savez(tmp_path / "x.npz", something=np.zeros(3))
    with pytest.raises(SystemExit, match="not a motion file"):
        read_motion(tmp_path / "x.npz")
