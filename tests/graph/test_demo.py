"""The demo pipeline, reduced (small real model): every artefact is written and readable."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.models import tiny_generator_checkpoint

pytestmark = pytest.mark.slow  # `make test-fast` skips it (README "Layout")

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed")
def test_demo_writes_every_artefact_readably(tmp_path: Path, ros_env: dict[str, str]) -> None:
    ckpt = tiny_generator_checkpoint(tmp_path / "gen")
    out = tmp_path / "demo"
    res = subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "demo.py"),
            "--checkpoint",
            str(ckpt),
            "--out",
            str(out),
            "--timeout",
            "400",
        ],
        env=dict(ros_env, MUJOCO_GL="osmesa"),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    # the demo's own sentence ("Why is the father cool?", espeak-ng) is heard exactly: the
    # recogniser decodes with the acoustic model adapted to espeak-ng's voice
    from robostar_asr.text import normalize

    assert normalize(summary["recognised_text"]) == normalize(summary["spoken_text"]), summary
    assert list(summary["tokens_per_scale"]) == ["d=8", "d=4", "d=2", "d=1"]
    assert summary["latency"]["text_to_first_motion_s"] is not None
    files = {k: Path(v) for k, v in summary["files"].items()}

    from robostar_core.bag import read_bag

    topics = {m.topic for m in read_bag(files["bag"])}
    assert {
        "/robostar/audio",
        "/robostar/text",
        "/robostar/sign_tokens",
        "/robostar/joint_reference",
        "/joint_states",
    } <= topics

    from pose_format import Pose
    from pose_format.utils.generic import detect_known_pose_format

    pose = Pose.read(files["pose"].read_bytes())
    assert np.asarray(pose.body.data).shape[0] == summary["motion_frames"]
    assert detect_known_pose_format(pose) == "holistic"

    import imageio.v2 as imageio

    reader = imageio.get_reader(files["video"])
    frame = reader.get_data(0)
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 1.0  # not blank

    for png in ("token_pyramid_png", "joint_tracking_png", "pose_and_robot_png"):
        assert files[png].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for csv_file in ("robot_csv", "robot_measured_csv"):
        assert files[csv_file].read_text().splitlines()[0].startswith("time_s,")
    assert np.load(files["smplx_npz"])["poses"].shape == (summary["motion_frames"], 165)  # AMASS
