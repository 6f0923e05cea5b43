"""Verdicts on the paper's claims: direction, seed noise, missing rows."""

from __future__ import annotations

from robostar_baselines.claims import CLAIMS, check_claim, seed_spread, verdict_table

SCALE = next(c for c in CLAIMS if c.key == "next_scale")
SEMANTICS = next(c for c in CLAIMS if c.key == "sc_gcc_semantics")


def geo(v: float, std: float = 0.0, n: int = 1) -> dict:
    return {m: (v, std, n) for m in ("pa_body", "pa_hand", "jpe_body", "jpe_hand")}


def test_the_paper_s_direction_beyond_the_seed_spread_is_reproduced() -> None:
    agg = {"ours": geo(3.0, 0.05, 2), "single_scale": geo(3.5, 0.05, 2)}
    v = check_claim(SCALE, agg)
    assert v.verdict == "reproduced" and {c.call for c in v.checks} == {"agrees"}
    assert v.checks[0].noise == 2 * 0.05


def test_a_gap_inside_the_seed_spread_is_noise_and_the_wrong_way_is_not_reproduced() -> None:
    agg = {"ours": geo(3.0, 0.2, 2), "single_scale": geo(3.1, 0.2, 2)}
    assert check_claim(SCALE, agg).verdict == "within noise"
    agg = {"ours": geo(3.6, 0.05, 2), "single_scale": geo(3.0, 0.05, 2)}
    assert check_claim(SCALE, agg).verdict == "not reproduced"
    mixed = {"ours": geo(3.0, 0.05, 2), "single_scale": geo(3.5, 0.05, 2)}
    mixed["ours"]["jpe_hand"] = (3.52, 0.05, 2)  # one metric within noise, the rest agree
    assert check_claim(SCALE, mixed).verdict == "partly reproduced"


def test_without_a_second_seed_small_relative_gaps_are_noise() -> None:
    agg = {"ours": geo(3.00), "single_scale": geo(3.03)}  # 1 %
    assert seed_spread(agg) == {}
    v = check_claim(SCALE, agg)
    assert v.verdict == "within noise" and v.checks[0].noise is None
    assert check_claim(SCALE, {"ours": geo(3.0), "single_scale": geo(3.3)}).verdict == "reproduced"


def test_dynamics_count_as_closeness_to_the_ground_truth_and_bleu_as_higher() -> None:
    def row(bleu4: float, dd: float, mr: float) -> dict:
        return {"bleu4": (bleu4, 0, 1), "dynamic_degree": (dd, 0, 1), "magnitude_ratio": (mr, 0, 1)}

    agg = {"gt": {"dynamic_degree": (0.8, 0.0, 1)}, "ours": row(9.0, 0.75, 0.9),
           "sc_only": row(5.0, 0.95, 1.3)}  # fmt: skip
    v = check_claim(SEMANTICS, agg)
    assert v.verdict == "reproduced", v.checks  # 0.75 is nearer 0.8 than 0.95 is
    agg["ours"]["dynamic_degree"] = (0.5, 0, 1)
    assert check_claim(SEMANTICS, agg).verdict == "not reproduced"


def test_missing_rows_are_not_run_and_the_table_has_a_row_per_claim() -> None:
    assert check_claim(SCALE, {"ours": geo(3.0)}).verdict == "not run"
    table = verdict_table({"ours": geo(3.0), "single_scale": geo(3.5)})
    rows = [r for r in table.splitlines() if r.startswith("| ") and "Claim" not in r]
    assert len(rows) == len(CLAIMS)
    assert "**reproduced**" in rows[0] and "3.96, 1.52, 3.87, 5.34" in rows[0]
    assert sum("**not run**" in r for r in rows) == len(CLAIMS) - 1


def test_a_table_s_one_line_check_names_what_is_beyond_the_seed_noise() -> None:
    from robostar_baselines.report import claim_check

    agg = {"ours": geo(3.0, 0.05, 2), "single_scale": geo(3.5, 0.05, 2)}
    agg["ours"]["pa_hand"] = (3.48, 0.05, 2)  # lower, but inside 2 seed spreads
    line = claim_check("scale", agg)
    assert "lower on 4/4" in line and "seed noise on 3/4 (pa_body, jpe_body, jpe_hand;" in line
