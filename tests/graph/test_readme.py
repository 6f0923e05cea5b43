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
