"""scripts/render_run.py end to end (offscreen OSMesa in a subprocess: MUJOCO_GL must be set
before mujoco is imported, which this test process already did)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "render_run.py"


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_render_run_writes_a_video_with_one_frame_per_motion_frame(tmp_path, suffix) -> None:
    rng = np.random.default_rng(0)
    motion = tmp_path / "clip.npz"
    np.savez(motion, data=0.05 * rng.standard_normal((4, 133)).astype(np.float32), fps=24.0)
    out = tmp_path / f"run{suffix}"
    env = {**os.environ, "MUJOCO_GL": "osmesa"}
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--motion", str(motion), "--out", str(out),
         "--width", "96", "--height", "64", "--skeleton"],
        env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    frames = [np.asarray(f) for f in imageio.get_reader(out)]
    assert len(frames) == 4
    h, w = frames[0].shape[:2]
    assert h == 64 and w == 64 + 96  # human panel (square) left of the robot
    assert np.ptp(frames[0][:, 64:]) > 0  # the robot panel is not blank


def test_render_run_rejects_other_formats(tmp_path) -> None:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--out", str(tmp_path / "x.avi")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode != 0 and ".mp4 or .gif" in proc.stderr
