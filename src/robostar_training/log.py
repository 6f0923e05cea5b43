"""Curve logging and progress bars, shared by the training loops (tokenizer, generator,
baselines, back-translator).

:class:`CurveLog` appends one JSON object per line to ``log.jsonl`` (flushed on every row, so
a killed run keeps its curve and ``plots.training_curves`` can draw a running one);
:func:`progress` is the one progress bar (tqdm, only on the main rank, off with
``enabled=False``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = ["CurveLog", "progress"]


class CurveLog:
    """``log.jsonl`` of a run: :meth:`write` appends a row, :meth:`read` returns them all.

    Args:
        path: the file (its folder is created); ``None`` keeps rows in memory only.
        resume: keep the rows already in the file (a resumed run) instead of starting anew.
        upto_step: with ``resume``, the step the run resumes from: rows of later steps (logged
            after the checkpoint the run resumes from was saved, and about to be logged again)
            are dropped from the file, so a resumed curve has each step once.
    """

    def __init__(
        self, path: str | Path | None, *, resume: bool = False, upto_step: int | None = None
    ) -> None:
        self.path = None if path is None else Path(path)
        self.rows: list[dict[str, Any]] = []
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if resume and self.path.is_file():
                self.rows = self.read(self.path)
                if upto_step is not None:
                    self.rows = [r for r in self.rows if r.get("step", upto_step) <= upto_step]
                self.path.write_text("".join(json.dumps(r) + "\n" for r in self.rows))
            else:
                self.path.write_text("")

    def write(self, row: dict[str, Any]) -> dict[str, Any]:
        """Append ``row`` (Python's json writes non-finite floats as NaN / Infinity, which
        ``json.loads`` reads back)."""
        self.rows.append(row)
        if self.path is not None:
            with open(self.path, "a", encoding="utf-8") as f:
                f.write(json.dumps(row) + "\n")
        return row

    @staticmethod
    def read(path: str | Path) -> list[dict[str, Any]]:
        """Every complete row of a log file (a torn last line of a killed run is skipped)."""
        rows = []
        for line in Path(path).read_text(encoding="utf-8").splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return rows


def progress(total: int | None, desc: str, *, enabled: bool = True, initial: int = 0) -> Any:
    """The training progress bar (tqdm); ``enabled=False`` (or not the main rank) hides it."""
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, desc=desc, disable=not enabled, dynamic_ncols=True)
