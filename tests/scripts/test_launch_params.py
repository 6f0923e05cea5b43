"""robostar.launch: -p NODE.PARAM=VALUE reaches the node's command line as -p PARAM:=VALUE."""

from __future__ import annotations

import argparse
import importlib

import pytest


def _hardware_argv(*params: str) -> list[str]:
    launch = importlib.import_module("robostar.launch")
    args = argparse.Namespace(
        controller="hardware", input="text", param=list(params), robot_domain=1,
        fake_robot=False, respawn=False, max_respawns=0, record=None, storage="mcap",
    )  # fmt: skip
    (spec,) = [s for s in launch.build_specs(args, {}) if s.name == "hardware"]
    return spec.argv


@pytest.mark.parametrize("spelling", ["hardware.armed=true", "hardware.armed:=true"])
def test_both_parameter_spellings_arm_the_bridge(spelling: str) -> None:
    argv = _hardware_argv(spelling, "hardware.network_interface=lo")
    assert "armed:=true" in argv and "network_interface:=lo" in argv
    assert not any(a.startswith("armed::") for a in argv)
    assert "dds_domain:=1" in argv
