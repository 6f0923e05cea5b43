"""Fixtures of the robostar_sim tests: the inline test robot and the project's robot model."""

from __future__ import annotations

import itertools
import os

import mujoco
import pytest

from robostar_sim.model import SimModel, build_sim_model
from tests.sim.robot_mjcf import robot_mjcf


@pytest.fixture(scope="session")
def test_robot_xml() -> str:
    """MJCF text of the inline G1 upper body + two 20-DoF hands (pelvis on a free joint)."""
    return robot_mjcf()


@pytest.fixture(scope="session")
def test_sim_model(test_robot_xml: str) -> SimModel:
    """The inline robot built into the torque-controlled simulation model (shared, read-only)."""
    return build_sim_model(mujoco.MjSpec.from_string(test_robot_xml))


_DOMAIN_BASE = 100 + (os.getpid() * 7) % 100  # per test process, so parallel runs differ
_domains = itertools.count()


@pytest.fixture
def dds_domain() -> int:
    """A DDS domain id no other test of this session used (100-229; Cyclone's default port
    mapping allows up to 232). Never reused, so no participant of an earlier test can be on it."""
    return 100 + (_DOMAIN_BASE - 100 + next(_domains)) % 130
