"""Shared pytest fixtures: a test-private ROS 2 environment for tests that use real DDS."""

from __future__ import annotations

import os
import random

import pytest


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """Environment for processes that talk over real DDS, isolated from other runs.

    A random ROS_DOMAIN_ID (100-199) keeps parallel test runs from cross-talking, and
    discovery is restricted to localhost. The returned dict is a full copy of os.environ
    (so the ROS wheels' bootstrap guard and LD_LIBRARY_PATH travel together, see the README)
    and is also applied to this process.
    """
    domain = str(random.Random(os.getpid() ^ id(monkeypatch)).randint(100, 199))
    monkeypatch.setenv("ROS_DOMAIN_ID", domain)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    return dict(os.environ)
