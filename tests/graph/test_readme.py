"""The README's topic table says exactly what topics.py defines."""

from __future__ import annotations

import re
from pathlib import Path

from robostar_generator.topics import TOPICS

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_topic_table_matches_topics_module() -> None:
    rows = re.findall(
        r"^\| `(/[^`]+)` \| `([^`]+)` \| ([A-Z_]+), KEEP_LAST (\d+), VOLATILE \|",
        README.read_text(),
        flags=re.M,
    )
    table = {name: (msgtype, rel, int(depth)) for name, msgtype, rel, depth in rows}
    expected = {
        t.name: (t.msgtype, "RELIABLE" if t.reliable else "BEST_EFFORT", t.depth)
        for t in TOPICS.values()
    }
    assert table == expected
