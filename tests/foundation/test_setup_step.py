"""The setup step is idempotent and rebuilds an interface package when a .msg changes.

Works on a temporary copy of robostar_msgs renamed to a test-only package, so the real
tree and the real robostar_msgs install are never touched; the copy's installed files are
removed again afterwards (cmake's install manifest lists them).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # `make test-fast` skips it (README "Layout")

ROOT = Path(__file__).resolve().parents[2]
SETUP = ROOT / "scripts" / "setup_env.py"
VENV = Path(sys.prefix)
PKG = "robostar_setup_test_msgs"


def run_setup(*args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("_ROS_WHEELS")}
    return subprocess.run(
        [sys.executable, str(SETUP), "--skip-system", "--venv", str(VENV), *args],
        capture_output=True,
        text=True,
        env=env,
        check=False,
        timeout=600,
    )


def import_field_names(msg: str) -> str:
    code = f"import {PKG}.msg as m; print(sorted(m.{msg}.get_fields_and_field_types()))"
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout


@pytest.fixture
def msgs_copy(tmp_path: Path):
    src = ROOT / "msgs" / "robostar_msgs"
    dst = tmp_path / "msgs" / PKG
    shutil.copytree(src, dst)
    for f in ("package.xml", "CMakeLists.txt"):
        p = dst / f
        p.write_text(p.read_text().replace("robostar_msgs", PKG))
    yield tmp_path
    manifest = tmp_path / "build" / PKG / "install_manifest.txt"
    if manifest.exists():
        for line in manifest.read_text().splitlines():
            Path(line).unlink(missing_ok=True)
    site = VENV / "lib" / "python3.11" / "site-packages"
    for leftover in [site / PKG, *site.glob(f"{PKG}-*.egg-info")]:
        shutil.rmtree(leftover, ignore_errors=True)
    (VENV / ".robostar" / f"msgs-{PKG}.stamp").unlink(missing_ok=True)


def test_setup_is_idempotent_and_rebuilds_on_msg_change(msgs_copy: Path) -> None:
    args = ("--msgs-dir", str(msgs_copy / "msgs"), "--build-dir", str(msgs_copy / "build"))

    first = run_setup(*args)
    assert first.returncode == 0, first.stdout + first.stderr
    assert f"building interface package {PKG}" in first.stdout
    assert "'data'" in import_field_names("MotionClip")

    second = run_setup(*args)
    assert second.returncode == 0, second.stdout + second.stderr
    assert second.stdout == "", f"second run did work:\n{second.stdout}"

    msg = msgs_copy / "msgs" / PKG / "msg" / "MotionClip.msg"
    msg.write_text(msg.read_text() + "float32 playback_speed   # added by the test [1]\n")
    third = run_setup(*args)
    assert third.returncode == 0, third.stdout + third.stderr
    assert f"building interface package {PKG}" in third.stdout
    assert "'playback_speed'" in import_field_names("MotionClip")


def test_broken_msg_fails_loudly_with_the_cmake_error(msgs_copy: Path) -> None:
    args = ("--msgs-dir", str(msgs_copy / "msgs"), "--build-dir", str(msgs_copy / "build"))
    bad = msgs_copy / "msgs" / PKG / "msg" / "AudioChunk.msg"
    bad.write_text(bad.read_text() + "not_a_type field_name\n")
    res = run_setup(*args)
    assert res.returncode != 0
    assert f"building {PKG} failed" in res.stderr
    assert "not_a_type" in res.stderr  # rosidl's own message, passed through
