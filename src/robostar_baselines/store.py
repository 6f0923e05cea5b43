"""Resumable results store: one JSON line per finished (variant, seed) under one study setup.

Each row carries ``key`` (``"<variant>/seed<seed>"``) and ``fingerprint`` (a hash of the study
options that change results: data subset, budget, sizes). A rerun skips every key already
stored with the same fingerprint; rows of another fingerprint are kept in the file but
ignored. A later row for the same key and fingerprint supersedes an earlier one.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from robostar_baselines.errors import StoreError


def result_key(name: str, seed: int) -> str:
    """``"<name>/seed<seed>"``."""
    return f"{name}/seed{int(seed)}"


def fingerprint(options: dict[str, Any]) -> str:
    """Short stable hash of a JSON-serialisable dict (sorted keys)."""
    blob = json.dumps(options, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


class ResultsStore:
    """JSON-lines file of result rows.

    Args:
        path: the ``.jsonl`` file (created on the first :meth:`add`).
        fingerprint: only rows with this fingerprint count as done.
    """

    def __init__(self, path: str | Path, fingerprint: str) -> None:
        self.path = Path(path)
        self.fingerprint = fingerprint

    def _read(self) -> list[dict[str, Any]]:
        if not self.path.is_file():
            return []
        rows = []
        for n, line in enumerate(self.path.read_text().splitlines(), start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as exc:
                raise StoreError(f"{self.path}:{n} is not valid JSON: {exc}") from None
            if not isinstance(row, dict) or "key" not in row or "fingerprint" not in row:
                raise StoreError(f"{self.path}:{n} lacks 'key' or 'fingerprint'")
            rows.append(row)
        return rows

    def rows(self) -> dict[str, dict[str, Any]]:
        """{key: latest row} of this fingerprint."""
        return {r["key"]: r for r in self._read() if r["fingerprint"] == self.fingerprint}

    def done(self, key: str) -> bool:
        """Whether ``key`` has a row of this fingerprint."""
        return key in self.rows()

    def get(self, key: str) -> dict[str, Any] | None:
        return self.rows().get(key)

    def add(self, key: str, row: dict[str, Any]) -> dict[str, Any]:
        """Append ``row`` under ``key`` (one line, flushed); returns the stored row."""
        full = {"key": key, "fingerprint": self.fingerprint, **row}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a") as f:
            f.write(json.dumps(full) + "\n")
        return full
