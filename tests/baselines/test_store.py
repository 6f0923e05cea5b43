"""Results store: resumable by key and fingerprint, malformed lines raise."""

from __future__ import annotations

import pytest

from robostar_baselines import ResultsStore, StoreError, fingerprint, result_key


def test_done_is_per_fingerprint(tmp_path) -> None:
    a = ResultsStore(tmp_path / "r.jsonl", fingerprint({"updates": 10}))
    b = ResultsStore(tmp_path / "r.jsonl", fingerprint({"updates": 20}))
    key = result_key("ours", 1)
    assert key == "ours/seed1" and not a.done(key)
    a.add(key, {"metrics": {"x": 1.0}})
    assert a.done(key) and not b.done(key)
    a.add(key, {"metrics": {"x": 2.0}})  # a later row supersedes
    assert a.get(key)["metrics"] == {"x": 2.0} and len(a.rows()) == 1


def test_fingerprint_is_order_independent() -> None:
    assert fingerprint({"a": 1, "b": 2}) == fingerprint({"b": 2, "a": 1})
    assert fingerprint({"a": 1}) != fingerprint({"a": 2})


def test_malformed_lines_raise(tmp_path) -> None:
    path = tmp_path / "r.jsonl"
    path.write_text('{"key": "x/seed0", "fingerprint": "f"}\nnot json\n')
    with pytest.raises(StoreError, match=r"r\.jsonl:2"):
        ResultsStore(path, "f").rows()
    path.write_text('{"fingerprint": "f"}\n')
    with pytest.raises(StoreError, match="lacks 'key'"):
        ResultsStore(path, "f").rows()
