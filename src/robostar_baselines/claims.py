"""The paper's comparative claims, each checked against the study's rows with a plain verdict.

A claim compares two rows (the one the paper finds better and the one it finds worse) on a set
of metrics. Per metric, the difference is taken in the metric's good direction (lower error,
higher BLEU or top-1, Dynamic Degree closer to the ground truth's, Magnitude Ratio closer to
1) and compared with the seed-to-seed spread of the study (the largest standard deviation over
seeds of any variant run with several seeds, per metric):

* **reproduced**: every metric goes the paper's way by more than ``NOISE_SIGMAS`` spreads;
* **not reproduced**: at least one metric goes the other way by more than that;
* **within noise**: no metric differs by more than that (or, with no repeated seed, when the
  rows differ by less than ``MIN_RELATIVE`` of the metric);
* **partly reproduced**: some metrics go the paper's way beyond the noise, none against it.

The paper's numbers (its Tables 1-4 and A.6, How2Sign, mT5-Large) are quoted beside ours; they
are not on the same data, so only directions are compared.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = [
    "CLAIMS",
    "Claim",
    "MetricCheck",
    "Verdict",
    "check_claim",
    "noise_bar",
    "seed_spread",
    "verdict_table",
]

NOISE_SIGMAS = 2.0
"""A difference counts when it exceeds this many seed-to-seed standard deviations."""
MIN_RELATIVE = 0.02
"""Without repeated seeds, differences under this fraction of the metric are called noise."""

GEOMETRY = ("pa_body", "pa_hand", "jpe_body", "jpe_hand")


@dataclass(frozen=True)
class Claim:
    """One comparative statement of the paper.

    Attributes:
        key: short name; text: the claim in words; source: where the paper makes it.
        better, worse: the study's variant names (the paper's winner first).
        metrics: metric keys compared.
        paper: ``{variant: {metric: value}}`` as printed in the paper.
    """

    key: str
    text: str
    source: str
    better: str
    worse: str
    metrics: tuple[str, ...]
    paper: Mapping[str, Mapping[str, float]]


def _geo(pa_b: float, pa_h: float, b: float, h: float) -> dict[str, float]:
    return {"pa_body": pa_b, "pa_hand": pa_h, "jpe_body": b, "jpe_hand": h}


_OURS = _geo(3.96, 1.52, 3.87, 5.34)
CLAIMS: tuple[Claim, ...] = (
    Claim("next_scale", "next-scale generation beats single-scale autoregression on all four "
          "geometric errors", "Table 2", "ours", "single_scale", GEOMETRY,
          {"ours": _OURS, "single_scale": _geo(4.66, 2.56, 4.43, 6.81)}),
    Claim("fsq_generation", "FSQ tokens generate better than VQ-VAE tokens at the same "
          "compression (all four)", "Table 3", "ours", "vq", GEOMETRY,
          {"ours": _OURS, "vq": _geo(4.75, 2.18, 4.62, 6.32)}),
    Claim("vq_reconstruction", "yet VQ-VAE reconstructs better than FSQ",
          "Table 3", "tokenizer_vq", "tokenizer_fsq", ("norm_mae", "norm_rmse"),
          {"tokenizer_vq": {"norm_mae": 0.4098, "norm_rmse": 0.5569},
           "tokenizer_fsq": {"norm_mae": 0.5221, "norm_rmse": 0.7053}}),
    Claim("sc_helps", "self-conditioning improves geometry (SC only vs neither)", "Table 4",
          "sc_only", "neither", GEOMETRY,
          {"sc_only": _geo(3.92, 1.54, 3.82, 5.07), "neither": _geo(4.19, 1.85, 4.06, 5.90)}),
    Claim("gcc_alone_hurts", "context corruption alone degrades geometry (neither vs GCC "
          "only)", "Table 4", "neither", "gcc_only", GEOMETRY,
          {"neither": _geo(4.19, 1.85, 4.06, 5.90), "gcc_only": _geo(4.25, 1.96, 4.10, 6.04)}),
    Claim("sc_gcc_semantics", "adding GCC to SC improves back-translation and dynamics",
          "Table 4", "ours", "sc_only", ("bleu4", "dynamic_degree", "magnitude_ratio"),
          {"ours": {"bleu4": 1.36, "dynamic_degree": 0.43, "magnitude_ratio": 0.52},
           "sc_only": {"bleu4": 1.14, "dynamic_degree": 0.34, "magnitude_ratio": 0.47}}),
    Claim("retrieval", "sign retrieval improves all four geometric errors", "Table A.6",
          "ours", "no_retrieval", GEOMETRY,
          {"ours": _OURS, "no_retrieval": _geo(4.68, 1.91, 4.58, 6.10)}),
    Claim("beats_pt", "RoBoSTAR beats Progressive Transformers on geometry, back-translation "
          "and dynamics", "Table 1", "ours", "progressive",
          (*GEOMETRY, "bleu4", "dynamic_degree", "magnitude_ratio"),
          {"ours": _OURS | {"bleu4": 1.36, "dynamic_degree": 0.432, "magnitude_ratio": 0.523},
           "progressive": _geo(10.85, 2.66, 10.84, 10.97)
           | {"bleu4": 0.91, "dynamic_degree": 0.245, "magnitude_ratio": 0.484}}),
    Claim("beats_soke", "RoBoSTAR beats SOKE on geometry and dynamics", "Table 1", "ours",
          "soke", (*GEOMETRY, "dynamic_degree", "magnitude_ratio"),
          {"ours": _OURS | {"dynamic_degree": 0.432, "magnitude_ratio": 0.523},
           "soke": _geo(5.73, 2.08, 5.73, 7.26)
           | {"dynamic_degree": 0.388, "magnitude_ratio": 0.515}}),
)  # fmt: skip


def _goodness(metric: str, value: float, gt: Mapping[str, float]) -> float:
    """Higher is better, whatever the metric."""
    if metric == "dynamic_degree":
        return -abs(value - gt.get("dynamic_degree", 0.8))
    if metric == "magnitude_ratio":
        return -abs(value - 1.0)
    if metric.startswith("bleu") or metric in ("own_top1", "word_recall"):
        return value
    return -value  # errors, freeze-tail, own/other ratio, reconstruction


@dataclass(frozen=True)
class MetricCheck:
    metric: str
    better: float  # mean of the paper's winner here
    worse: float
    margin: float  # goodness(better) - goodness(worse): > 0 = the paper's way
    noise: float | None  # NOISE_SIGMAS x the seed spread (None: no repeated seed)
    call: str  # "agrees", "disagrees", "noise"


@dataclass(frozen=True)
class Verdict:
    claim: Claim
    verdict: str  # reproduced / not reproduced / within noise / partly reproduced / not run
    checks: tuple[MetricCheck, ...]


def seed_spread(agg: Mapping[str, Mapping[str, tuple[float, float, int]]]) -> dict[str, float]:
    """{metric: largest std over seeds among variants run with >= 2 seeds}."""
    out: dict[str, float] = {}
    for stats in agg.values():
        for m, (_mean, std, n) in stats.items():
            if n >= 2:
                out[m] = max(out.get(m, 0.0), float(std))
    return out


def noise_bar(metric: str, a: float, b: float, spread: Mapping[str, float]) -> float:
    """How far two rows' ``metric`` values ``a``, ``b`` must differ to count: ``NOISE_SIGMAS``
    seed spreads, or without a repeated seed ``MIN_RELATIVE`` of the larger value."""
    if spread.get(metric, 0.0) > 0:
        return NOISE_SIGMAS * spread[metric]
    return MIN_RELATIVE * max(abs(a), abs(b), 1e-12)


def check_claim(
    claim: Claim,
    agg: Mapping[str, Mapping[str, tuple[float, float, int]]],
    spread: Mapping[str, float] | None = None,
) -> Verdict:
    """The verdict on ``claim`` from aggregated rows ``{variant: {metric: (mean, std, n)}}``."""
    spread = seed_spread(agg) if spread is None else spread
    gt = {m: v[0] for m, v in agg.get("gt", {}).items()}
    if claim.better not in agg or claim.worse not in agg:
        return Verdict(claim, "not run", ())
    checks = []
    for m in claim.metrics:
        if m not in agg[claim.better] or m not in agg[claim.worse]:
            continue
        b, w = agg[claim.better][m][0], agg[claim.worse][m][0]
        margin = _goodness(m, b, gt) - _goodness(m, w, gt)
        noise = NOISE_SIGMAS * spread[m] if spread.get(m, 0.0) > 0 else None
        bar = noise_bar(m, b, w, spread)
        call = "noise" if abs(margin) <= bar else ("agrees" if margin > 0 else "disagrees")
        checks.append(MetricCheck(m, b, w, margin, noise, call))
    calls = [c.call for c in checks]
    if not calls:
        verdict = "not run"
    elif "disagrees" in calls:
        verdict = "not reproduced"
    elif all(c == "agrees" for c in calls):
        verdict = "reproduced"
    elif "agrees" in calls:
        verdict = "partly reproduced"
    else:
        verdict = "within noise"
    return Verdict(claim, verdict, tuple(checks))


def verdict_table(
    agg: Mapping[str, Mapping[str, tuple[float, float, int]]],
    claims: Sequence[Claim] = CLAIMS,
) -> str:
    """Markdown: one row per claim (the paper's numbers, ours, the verdict)."""
    spread = seed_spread(agg)
    lines = [
        "| Claim (paper) | Metrics | Paper: better / worse | Here: better / worse | Verdict |",
        "|---|---|---|---|---|",
    ]

    def fmt(d: Mapping[str, Any], metrics: Sequence[str]) -> str:
        return ", ".join(f"{d[m]:.3g}" if m in d else "-" for m in metrics)

    for c in claims:
        v = check_claim(c, agg, spread)
        here_b = {k.metric: k.better for k in v.checks}
        here_w = {k.metric: k.worse for k in v.checks}
        calls = ", ".join(f"{k.metric} {k.call}" for k in v.checks)
        lines.append(
            f"| {c.text} ({c.source}; `{c.better}` vs `{c.worse}`) | {', '.join(c.metrics)} | "
            f"{fmt(c.paper[c.better], c.metrics)} / {fmt(c.paper[c.worse], c.metrics)} | "
            f"{fmt(here_b, c.metrics)} / {fmt(here_w, c.metrics)} | **{v.verdict}**"
            + (f" ({calls})" if calls else "")
            + " |"
        )
    return "\n".join(lines)
