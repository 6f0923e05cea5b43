"""The README's topic table says exactly what topics.py defines."""

from __future__ import annotations

import re
from pathlib import Path

from robostar_core.topics import TOPICS

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_topic_table_matches_topics_module() -> None:
    rows = re.findall(r"^\| `(/[^`]+)` \| `([^`]+)` \| ([^|]+) \|", README.read_text(), flags=re.M)
    table = {name: (msgtype, qos) for name, msgtype, qos in rows}
    expected = {t.name: (t.msgtype, t.qos_summary) for t in TOPICS.values()}
    assert table == expected


def test_readme_pacing_table_gives_the_node_defaults() -> None:
    """The "Keeping up with a speaker" table lists every lag-policy and tempo parameter of the
    retarget node with its real default."""
    import pytest

    pytest.importorskip("rclpy")
    from robostar_retarget.node import PARAMETERS

    rows = re.findall(r"^\| `retarget\.(\w+)` \| `?([^|`]+)`? \|", README.read_text(), flags=re.M)
    table = {name: value.strip() for name, value in rows}
    assert set(table) == {
        "max_lag_s",
        "drop",
        "catch_up_lag_s",
        "max_tempo",
        "min_gap_s",
        "corner_margin_m",
    }
    for name, value in table.items():
        default = PARAMETERS[name].default
        assert (float(value) == default) if isinstance(default, float) else value == default
