"""The product as a user installs it: a wheel in a fresh venv, run from a temporary directory.

The wheel is built from this checkout and installed without dependencies into a new venv whose
only link to the project is a ``.pth`` line naming the dependencies' site-packages (torch, ROS,
MuJoCo... are not installed twice) and the ROS wheels' library path, set as their bootstrapper
would. ``src/`` is on no path, and no command runs from the checkout: everything the jobs need
must come from the wheel (the embedded default model, the robot model, the ASR assets). What does
not: the ROS interface package ``robostar_msgs``, built by ``scripts/setup_env.py`` into the
environment as a ROS interface package is (a compiled type-support library, not wheel data).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from robostar.cli import JOBS

pytestmark = pytest.mark.slow  # `make test-fast` skips it (README "Layout")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str]]:
    """(venv, environment) of the wheel installed into a fresh venv."""
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp / "dist"), str(ROOT)],
        check=True, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    (wheel,) = (tmp / "dist").glob("robostar-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install",
         "--no-deps", "-q", str(wheel)],
        check=True, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    site = next((venv / "lib").glob("python3.*/site-packages"))
    deps = next(p for p in map(Path, sys.path) if p.name == "site-packages" and p.is_dir())
    (site / "_robostar_deps.pth").write_text(f"{deps}\n")
    libs = [str(Path(sys.prefix) / "lib"), *map(str, sorted(deps.glob("ros_*.libs")))]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(
        PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}",
        LD_LIBRARY_PATH=os.pathsep.join([*libs, env.get("LD_LIBRARY_PATH", "")]),
        _ROS_WHEELS_BOOTSTRAP_COMPLETE="1",  # the library path above is what it would set
        AMENT_PREFIX_PATH=sys.prefix,
        ROS_DOMAIN_ID=str(150 + os.getpid() % 50),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    return venv, env


def run(venv: Path, env: dict[str, str], cwd: Path, *args: str, timeout: float = 120):
    return subprocess.run(
        [str(venv / "bin" / "robostar"), *args],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout,
    )  # fmt: skip


@pytest.mark.slow
def test_every_job_is_a_command_of_the_installed_wheel(installed, tmp_path: Path) -> None:
    venv, env = installed
    where = subprocess.run(
        [str(venv / "bin" / "python"), "-c",
         "import robostar, robostar_generator, robostar_sim; print(robostar.__file__)"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert where.returncode == 0, where.stderr
    assert Path(where.stdout.strip()).is_relative_to(venv), "imported from the checkout"
    helped = run(venv, env, tmp_path, "--help")
    assert helped.returncode == 0, helped.stderr
    for job in [*JOBS, "generate", "retarget", "simulate", "export"]:
        assert job in helped.stdout, job
    for job in JOBS:  # each job's own --help, from the wheel
        out = run(venv, env, tmp_path, job, "--help")
        assert out.returncode == 0 and "usage" in out.stdout, (job, out.stderr[-2000:])


@pytest.mark.slow
def test_the_installed_graph_signs_a_sentence_and_records_it(installed, tmp_path: Path) -> None:
    from robostar_core.bag import read_bag

    venv, env = installed
    bag = tmp_path / "bag"
    log = (tmp_path / "launch.log").open("w")
    graph = subprocess.Popen(
        [str(venv / "bin" / "robostar"), "launch", "--record", str(bag)],
        cwd=tmp_path, env=env, stdout=log, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        said = run(
            venv, env, tmp_path, "say", "--wait", "--discovery-timeout", "120",
            "Nice to meet you.", timeout=300,
        )  # fmt: skip
        time.sleep(1.0)
    finally:
        graph.send_signal(2)
        graph.wait(timeout=60)
        log.close()
    out = (tmp_path / "launch.log").read_text()
    assert said.returncode == 0, said.stdout + said.stderr + out[-4000:]
    assert "say: done" in said.stdout
    texts = [m.message.data for m in read_bag(bag, topics=["/robostar/text"])]
    assert texts == ["Nice to meet you."]
    assert sum(1 for _ in read_bag(bag, topics=["/robostar/joint_reference"])) > 10
    assert "Loading weights" not in out  # no third-party progress bars in node logs
    assert not any(tmp_path.glob("outputs")), "the graph wrote into the working directory"
