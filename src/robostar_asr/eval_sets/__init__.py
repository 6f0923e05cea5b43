"""Evaluation sets of the speech front end that ship with the package.

``open_domain.txt``: 52 everyday English sentences outside the SynthSign grammar, written for
this project before any tuning; :func:`open_domain_set` returns its validation half (tuning
is allowed on it) and its held-out half (never used for a choice).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["OPEN_DOMAIN_FILE", "open_domain_set"]

OPEN_DOMAIN_FILE = Path(__file__).resolve().parent / "open_domain.txt"


def open_domain_set(path: str | Path = OPEN_DOMAIN_FILE) -> dict[str, list[str]]:
    """``{"val": [...], "test": [...]}``: the sentences before / after the file's
    ``# --- held out`` line (other ``#`` lines and blank lines are skipped)."""
    halves: dict[str, list[str]] = {"val": [], "test": []}
    part = "val"
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.startswith("# --- held out"):
            part = "test"
        elif line.strip() and not line.startswith("#"):
            halves[part].append(line.strip())
    return halves
