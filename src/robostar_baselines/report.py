"""Markdown report and figures of an ablation study (from the results store's rows).

``write_report`` writes ``report.md`` with one table per paper table (mean, and +- std over
seeds when there are several), a per-comparison check of the paper's claimed direction, and
three matplotlib figures under ``figures/``: training curves, metric bars, dynamics histograms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robostar_baselines.variants import BY_NAME, TABLES

GEOMETRY = ("pa_body", "pa_hand", "jpe_body", "jpe_hand")
DYNAMICS = ("dynamic_degree", "magnitude_ratio", "freeze_tail")
BLEU = ("bleu1", "bleu4")
HEADERS = {
    "pa_body": "DTW-PA Body",
    "pa_hand": "DTW-PA Hand",
    "jpe_body": "DTW-JPE Body",
    "jpe_hand": "DTW-JPE Hand",
    "dynamic_degree": "Dynamic (->0.8)",
    "magnitude_ratio": "Magnitude (->1)",
    "freeze_tail": "Freeze-tail",
    "bleu1": "BLEU-1",
    "bleu4": "BLEU-4",
    "norm_mae": "Norm. MAE",
    "norm_rmse": "Norm. RMSE",
    "compression_ratio": "Compression",
    "length_ratio": "Length ratio",
    "word_recall": "Word recall",
    "own_top1": "Own top-1",
    "own_other_ratio": "Own/other",
}
TEXT = ("own_top1", "own_other_ratio")
TABLE_COLUMNS = {
    "main": (*GEOMETRY, *DYNAMICS, *BLEU, "word_recall", *TEXT, "length_ratio"),
    "scale": (*GEOMETRY, *DYNAMICS, *BLEU, *TEXT),
    "quantizer": ("norm_mae", "norm_rmse", "compression_ratio", *GEOMETRY, *BLEU, *TEXT),
    "sc_gcc": (*GEOMETRY, *DYNAMICS, *BLEU, *TEXT),
    "backbone": (*GEOMETRY, *TEXT),
    "retrieval": (*GEOMETRY, *BLEU, "word_recall", *TEXT),
}
# (better variant, worse variant, what the paper reports) per paired comparison.
CLAIMS = {
    "scale": ("ours", "single_scale", "next-scale lower on all four geometric errors"),
    "quantizer": ("ours", "vq", "FSQ generates better on all four despite worse reconstruction"),
    "backbone": ("large", "ours", "the larger backbone lower on all four"),
    "retrieval": ("ours", "no_retrieval", "retrieval lower on all four"),
}
FIGURES = ("training_curves.png", "metric_bars.png", "dynamics_histograms.png")


def aggregate(
    rows: Mapping[str, Mapping[str, Any]],
) -> dict[str, dict[str, tuple[float, float, int]]]:
    """{variant: {metric: (mean, std, n_seeds)}} over the rows' seeds."""
    by: dict[str, dict[str, list[float]]] = {}
    for row in rows.values():
        for k, v in row.get("metrics", {}).items():
            by.setdefault(row["variant"], {}).setdefault(k, []).append(float(v))
    return {
        var: {k: (float(np.mean(v)), float(np.std(v)), len(v)) for k, v in ms.items()}
        for var, ms in by.items()
    }


def _cell(agg: Mapping[str, Any], variant: str, metric: str) -> str:
    stats = agg.get(variant, {}).get(metric)
    if stats is None:
        return "n/a"
    mean, std, n = stats
    digits = 1 if metric == "compression_ratio" else 2 if metric.startswith("bleu") else 3
    return f"{mean:.{digits}f}" + (f" ± {std:.{digits}f}" if n > 1 else "")


def table_markdown(key: str, agg: Mapping[str, Any]) -> str:
    """One Markdown table of :data:`~robostar_baselines.variants.TABLES`."""
    title, rows = TABLES[key]
    cols = TABLE_COLUMNS[key]
    scored = {m for ms in agg.values() for m in ms}
    cols = tuple(c for c in cols if c not in BLEU or c in scored)  # BLEU only with a judge
    lines = [f"### {title}", "", "| Variant | " + " | ".join(HEADERS[c] for c in cols) + " |"]
    lines.append("|---" * (len(cols) + 1) + "|")
    if key == "main" and "gt" in agg:
        lines.append("| GT | " + " | ".join(_cell(agg, "gt", c) for c in cols) + " |")
    if key == "main" and "lexicon" in agg:
        lines.append(
            "| Lexicon concatenation | " + " | ".join(_cell(agg, "lexicon", c) for c in cols) + " |"
        )
    quant = {"ours": "tokenizer_fsq", "vq": "tokenizer_vq"}
    for label, var in rows:
        cells = []
        for c in cols:
            src = (
                quant.get(var, var) if c in ("norm_mae", "norm_rmse", "compression_ratio") else var
            )
            cells.append(_cell(agg, src, c))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def claim_check(key: str, agg: Mapping[str, Any]) -> str:
    """One sentence: how many of the four geometric errors go the paper's way."""
    if key in CLAIMS:
        better, worse, paper = CLAIMS[key]
        if better not in agg or worse not in agg:
            return f"*Check*: not run (needs `{better}` and `{worse}`)."
        wins = [m for m in GEOMETRY if agg[better][m][0] < agg[worse][m][0]]
        verdict = "agrees" if len(wins) == 4 else ("partly agrees" if wins else "disagrees")
        from robostar_baselines.claims import noise_bar, seed_spread

        spread = seed_spread(agg)
        b, w = agg[better], agg[worse]
        clear = [m for m in wins if w[m][0] - b[m][0] > noise_bar(m, b[m][0], w[m][0], spread)]
        extra = ""
        if key == "quantizer" and "tokenizer_fsq" in agg and "tokenizer_vq" in agg:
            vq_rec = agg["tokenizer_vq"]["norm_mae"][0] < agg["tokenizer_fsq"]["norm_mae"][0]
            extra = (
                f" VQ-VAE reconstructs {'better' if vq_rec else 'worse'} than FSQ (paper: better)."
            )
        label = dict((v, lab) for lab, v in TABLES[key][1])[better]
        return (
            f"*Check*: paper: {paper}. Here *{label}* is lower on "
            f"{len(wins)}/4 ({', '.join(wins) or 'none'}): {verdict}; by more than the seed "
            f"noise on {len(clear)}/4 ({', '.join(clear) or 'none'}; the claims table's "
            f"verdict).{extra}"
        )
    if key == "sc_gcc":
        names = ["neither", "gcc_only", "sc_only", "ours"]
        have = [n for n in names if n in agg]
        if len(have) < 4:
            return "*Check*: not all four SC/GCC rows were run."
        geo = {n: sum(agg[n][m][0] for m in GEOMETRY) for n in have}
        dyn = {
            n: abs(agg[n]["dynamic_degree"][0] - 0.8) + abs(agg[n]["magnitude_ratio"][0] - 1.0)
            for n in have
        }
        best_geo = min(geo, key=geo.get)
        best_dyn = min(dyn, key=dyn.get)
        bleu = ""
        if all("bleu4" in agg[n] for n in have):
            best_bleu = max(have, key=lambda n: agg[n]["bleu4"][0])
            bleu = f" The highest BLEU-4 is `{best_bleu}`."
        return (
            "*Check*: paper: SC only has the best geometry, SC+GCC the best dynamics and BLEU, "
            f"GCC alone hurts geometry. Here the lowest summed geometric error is "
            f"`{best_geo}`, the dynamics closest to GT (|DD-0.8|+|MR-1|) is `{best_dyn}`; "
            f"GCC only vs Neither summed geometry: {geo['gcc_only']:.3f} vs {geo['neither']:.3f}."
            + bleu
        )
    if key == "main":
        if "progressive" not in agg or "ours" not in agg:
            return "*Check*: not run."
        pt, ours = agg["progressive"], agg["ours"]
        return (
            "*Check*: paper: the continuous regressor (PT) collapses (Dynamic 0.245, Magnitude "
            f"0.484 vs GT 0.804 / 1). Here PT: Dynamic {pt['dynamic_degree'][0]:.3f}, Magnitude "
            f"{pt['magnitude_ratio'][0]:.3f}, Freeze-tail {pt['freeze_tail'][0]:.3f}; Ours: "
            f"{ours['dynamic_degree'][0]:.3f}, {ours['magnitude_ratio'][0]:.3f}, "
            f"{ours['freeze_tail'][0]:.3f}."
        )
    return ""


def _curves(rows: Mapping[str, Mapping[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = {"next-scale variants": [], "baselines": [], "tokenizers": []}
    for row in rows.values():
        if not row.get("curve"):
            continue
        kind = row.get("type")
        var = row["variant"]
        g = (
            "tokenizers"
            if kind == "tokenizer"
            else ("next-scale variants" if BY_NAME[var].kind == "next_scale" else "baselines")
        )
        groups[g].append(row)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for ax, (title, rs) in zip(axes, groups.items(), strict=True):
        for r in sorted(rs, key=lambda r: r["key"]):
            steps = [c["step"] for c in r["curve"]]
            ax.plot(steps, [c["loss"] for c in r["curve"]], label=r["key"], lw=1)
        ax.set_title(title)
        ax.set_xlabel("update")
        ax.set_ylabel("training loss")
        ax.set_yscale("log")
        if rs:
            ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _bars(agg: Mapping[str, Any], order: Sequence[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = (*GEOMETRY, *DYNAMICS)
    fig, axes = plt.subplots(1, len(metrics), figsize=(3 * len(metrics), 4))
    for ax, m in zip(axes, metrics, strict=True):
        names = [v for v in order if m in agg.get(v, {})]
        means = [agg[v][m][0] for v in names]
        stds = [agg[v][m][1] for v in names]
        ax.bar(range(len(names)), means, yerr=stds, color="tab:blue")
        ax.set_xticks(range(len(names)), names, rotation=70, fontsize=7)
        ax.set_title(HEADERS[m], fontsize=9)
        ref = {"dynamic_degree": 0.8, "magnitude_ratio": 1.0}.get(m)
        if ref is not None:
            ax.axhline(ref, color="k", ls="--", lw=1)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _histograms(rows: Mapping[str, Mapping[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pick = ("gt", "progressive", "soke", "ours")
    per: dict[str, dict[str, list[float]]] = {}
    for row in rows.values():
        if row["variant"] in pick and "per_sequence" in row:
            d = per.setdefault(row["variant"], {"dynamic_degree": [], "magnitude": []})
            for k in d:
                d[k] += row["per_sequence"][k]
    gt_mag = float(np.mean(per["gt"]["magnitude"])) if "gt" in per else 1.0
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    top = max((max(d["magnitude"]) for d in per.values() if d["magnitude"]), default=1.0)
    mag_bins = np.linspace(0.0, max(top / max(gt_mag, 1e-12), 1.0) * 1.05, 31)
    for var in pick:
        if var not in per:
            continue
        axes[0].hist(per[var]["dynamic_degree"], bins=np.linspace(0, 1, 21), alpha=0.5, label=var)
        mags = np.asarray(per[var]["magnitude"]) / max(gt_mag, 1e-12)
        axes[1].hist(mags, bins=mag_bins, alpha=0.5, label=var)
    axes[0].set_xlabel("per-sequence Dynamic Degree")
    axes[1].set_xlabel("per-sequence mean transition / GT mean")
    for ax in axes:
        ax.set_ylabel("sequences")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(
    rows: Mapping[str, Mapping[str, Any]],
    report_dir: str | Path,
    *,
    setup: Mapping[str, Any],
    command: str,
    notes: str = "",
    history: str = "",
) -> Path:
    """Write ``report.md`` and ``figures/*.png`` into ``report_dir``; returns the .md path.

    Args:
        rows: the results store's {key: row}.
        setup: what the report states as budget, seeds, data (printed as a list).
        command: the command that regenerates every number.
        notes: free Markdown appended after the tables (findings, caveats).
        history: Markdown of the older studies (a clearly marked last section).
    """
    out = Path(report_dir)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    agg = aggregate(rows)
    order = [v for v in ("gt", *BY_NAME) if v in agg]
    _curves(rows, fig_dir / FIGURES[0])
    _bars(agg, order, fig_dir / FIGURES[1])
    _histograms(rows, fig_dir / FIGURES[2])
    lines = ["# Ablation study at CPU scale", ""]
    lines += ["Regenerate every number and figure with:", "", "```", command, "```", ""]
    from robostar_baselines.claims import NOISE_SIGMAS, seed_spread, verdict_table

    spread = seed_spread(agg)
    shown = ", ".join(
        f"{m} {s:.3g}" for m, s in sorted(spread.items()) if m in ("jpe_body", "jpe_hand", "bleu4")
    )
    lines += [
        "## The paper's claims",
        "",
        verdict_table(agg),
        "",
        (
            f"A metric agrees (or disagrees) when the two rows differ by more than "
            f"{NOISE_SIGMAS:g} seed-to-seed standard deviations (the largest over the variants "
            f"run with several seeds, e.g. {shown}); "
            if spread
            else "Only one seed so far: a metric counts as noise when the rows differ by less "
            "than 2 % of it (a second seed replaces this with the measured spread). "
        )
        + "The paper's numbers are on How2Sign with mT5-Large, ours on SynthSign at CPU scale: "
        "only the directions are compared (`robostar_baselines/claims.py`).",
        "",
    ]
    lines += ["## Setup", ""] + [f"- **{k}**: {v}" for k, v in setup.items()] + [""]
    lines += [
        "Geometric errors are cumulative DTW costs [m] (not length-normalised, as in the paper); "
        "hand = mean of both hands; cumulative costs grow with the generated length. Dynamics: "
        "z-statistics of the training split (std floored at 1e-2), tau from the test GT. "
        "Length ratio = generated / reference frames (mean). "
        + (
            "BLEU-1/4: corpus BLEU of the frozen back-translator's output on the test motions "
            "(generated motions linearly resampled to the reference length; GT row = the test "
            "motions themselves)."
            if any("bleu4" in ms for ms in agg.values())
            else "No back-translator was given, so there are no BLEU columns."
        ),
        "",
        "## Tables",
        "",
    ]
    for key in TABLES:
        lines += [table_markdown(key, agg), "", claim_check(key, agg), ""]
    lines += ["## Figures", ""]
    lines += [f"![{f}](figures/{f})" for f in FIGURES] + [""]
    runtime = [
        f"| {r['key']} | {r.get('parameters', '')} | {r.get('train_s', r.get('wall_s', ''))} | "
        f"{r.get('eval_s', '')} |"
        for r in sorted(rows.values(), key=lambda r: r["key"])
        if r.get("type") in ("generation", "tokenizer")
    ]
    lines += [
        "## Run times",
        "",
        "| run | parameters | train [s] | eval [s] |",
        "|---|---|---|---|",
    ]
    lines += [*runtime, ""]
    if notes:
        lines += ["## Notes", "", notes.strip(), ""]
    if history:
        lines += ["## History: older studies (not comparable with the tables above)", ""]
        lines += [history.strip(), ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
