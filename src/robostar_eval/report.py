"""The paper's Table 1 layout as Markdown: GT reference row, method rows, best in bold.

Columns: DTW-PA-JPE body/hand, DTW-JPE body/hand (lower is better; GT shows "--"),
back-translation BLEU-1..4 (higher is better), Dynamic Degree (closest to 0.8), Magnitude
Ratio (closest to 1), Freeze-tail (lower), text dependence (own-sentence top-1, higher; own/other
cost ratio, lower; :mod:`robostar_eval.text_dependence`), word recall (higher;
:mod:`robostar_eval.word_recall`; GT's value is the metric's ceiling), then any
embodiment metrics present. Among the
method rows (GT excluded) the best value of a column is **bold** and the second best
<u>underlined</u>, as in the paper.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["COLUMNS", "Column", "markdown_table"]


@dataclass(frozen=True)
class Column:
    """One table column: result key, header, and what "better" means.

    ``better``: ``"min"``, ``"max"``, ``"target"`` (closest to ``target``) or ``None`` (no
    ranking). ``digits``: decimals printed.
    """

    key: str
    header: str
    better: str | None = "min"
    target: float = 0.0
    digits: int = 2


COLUMNS: tuple[Column, ...] = (
    Column("pa_body", "DTW-PA-JPE Body ↓"),
    Column("pa_hand", "DTW-PA-JPE Hand ↓"),
    Column("jpe_body", "DTW-JPE Body ↓"),
    Column("jpe_hand", "DTW-JPE Hand ↓"),
    Column("bleu1", "B-1 ↑", "max"),
    Column("bleu2", "B-2 ↑", "max"),
    Column("bleu3", "B-3 ↑", "max"),
    Column("bleu4", "B-4 ↑", "max"),
    Column("dynamic_degree", "Dynamic ↔0.8", "target", 0.8, 3),
    Column("magnitude_ratio", "Magnitude ↔1", "target", 1.0, 3),
    Column("freeze_tail", "Freeze-tail ↓", "min", 0.0, 3),
    Column("own_top1", "Own top-1 ↑", "max", digits=2),
    Column("own_other_ratio", "Own/other ↓", "min", digits=2),
    Column("word_recall", "Words ↑", "max", digits=3),
    Column("word_recall_joints", "Words (joints) ↑", "max", digits=3),
)


def _badness(col: Column, v: float) -> float:
    if col.better == "min":
        return v
    if col.better == "max":
        return -v
    return abs(v - col.target)


def markdown_table(
    rows: Mapping[str, Mapping[str, float]],
    *,
    gt: Mapping[str, float] | None = None,
    extra: tuple[Column, ...] = (),
) -> str:
    """Render ``{method: {key: value}}`` (and the GT reference row) as a Markdown table.

    Columns whose key no row (nor GT) has are left out; a missing value prints "--".
    """
    cols = [
        c
        for c in (*COLUMNS, *extra)
        if any(c.key in r for r in rows.values()) or (gt and c.key in gt)
    ]
    ranks: dict[tuple[str, str], int] = {}
    for c in cols:
        if c.better is None:
            continue
        vals = [
            (_badness(c, float(r[c.key])), m)
            for m, r in rows.items()
            if c.key in r and np.isfinite(r[c.key])
        ]
        distinct = sorted({round(b, 12) for b, _ in vals})
        for b, m in vals:
            rank = distinct.index(round(b, 12))
            if rank < 2 and len(vals) > 1:
                ranks[(m, c.key)] = rank

    def cell(method: str | None, row: Mapping[str, float], c: Column) -> str:
        if c.key not in row or not np.isfinite(row[c.key]):
            return "--"
        s = f"{float(row[c.key]):.{c.digits}f}"
        r = ranks.get((method, c.key)) if method is not None else None
        return f"**{s}**" if r == 0 else f"<u>{s}</u>" if r == 1 else s

    lines = [
        "| Method | " + " | ".join(c.header for c in cols) + " |",
        "|---|" + "|".join(":-:" for _ in cols) + "|",
    ]
    if gt is not None:
        lines.append("| GT | " + " | ".join(cell(None, gt, c) for c in cols) + " |")
    for m, r in rows.items():
        lines.append(f"| {m} | " + " | ".join(cell(m, r, c) for c in cols) + " |")
    return "\n".join(lines)
