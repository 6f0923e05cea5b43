"""The benchmarks this project reports numbers from still run and print what they claim.

Smoke runs on the smallest inputs; no speed is asserted (speed targets live in the benchmarks'
own output, never in tests).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(script: str, *args: str, timeout: float = 300) -> dict:
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / script), *args],
        capture_output=True, text=True, timeout=timeout, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout)


def test_bench_sim_reports_rtf_and_table6_rows(tmp_path: Path) -> None:
    report = _run("bench_sim.py", "--sequences", "1", "--rtf-repeats", "2",
                  "--out", str(tmp_path / "sim.json"))  # fmt: skip
    rtf = report["rtf"]
    assert len(rtf["tracking_cpu_per_run"]) == 2 and all(r > 0 for r in rtf["tracking_cpu_per_run"])
    assert rtf["tracked_seconds"] > 0 and rtf["joints"] == 57
    row = report["execution"]["GT (SynthSign test)"]
    assert row["sequences"] == 1
    for key in ("elbow_cm", "wrist_cm", "wrist_orientation_deg", "joint_mae_deg"):
        assert 0 <= row["metrics"][key]["mean"] < 10  # cm / deg: a tracking robot, not a crash
    speeds = report["speeds_streaming_gt"]
    slow, fast = speeds["tempo_1"], speeds["tempo_1.3"]
    assert slow["control_steps"] > fast["control_steps"] > 500  # faster: fewer steps
    assert slow["mean_tempo"] == 1.0 < fast["mean_tempo"] <= 1.3
    for row in (slow, fast):
        assert 0 < row["hands"]["peak_over_vendor_velocity"] < 2
        assert "finger" in row["hands"]["peak_joint"]
        assert "finger" not in row["arms_waist"]["peak_joint"]
        assert 0 < row["joint_mae_rad"] < 0.05
    assert speeds["mae_ratio_fast_over_1"] == fast["joint_mae_rad"] / slow["joint_mae_rad"]
    assert slow["corner_frames"] == 0 <= fast["corner_frames"]  # no corners at tempo 1
    assert report["retarget"]["tempo_corner_check"] is True
    assert json.loads((tmp_path / "sim.json").read_text()) == report


def test_bench_sim_speeds_only_with_other_retargeter_clearances() -> None:
    report = _run("bench_sim.py", "--what", "speeds", "--split", "val", "--offset", "3",
                  "--sequences", "1", "--hand-margin", "0.004",
                  "--arm-min-distance", "0.015", "--two-hand-distance", "0.03",
                  "--two-hand-approach", "0.4", "--sweep-depth", "0.002",
                  "--no-corner-check")  # fmt: skip
    assert "rtf" not in report and "execution" not in report
    assert report["sentences"] == {"split": "val", "offset": 3, "n": 1}
    assert report["retarget"] == {
        "hand_margin_m": 0.004,
        "sweep_depth_m": 0.002,
        "arm_min_distance_m": 0.015,
        "two_hand_min_distance_m": 0.03,
        "two_hand_approach_gain": 0.4,
        "tempo_corner_check": False,
    }
    speeds = report["speeds_streaming_gt"]
    assert speeds["tempo_1"]["control_steps"] > 500
    assert speeds["tempo_1"]["corner_frames"] == speeds["tempo_1.3"]["corner_frames"] == 0


def test_bench_anchor_compares_with_plain_mink_and_a_bare_step() -> None:
    """The anchor bench runs end to end; the embedded robot stands in for the public G1 model
    (not shipped), which has the same arm body names."""
    embedded = ROOT / "src/robostar_core/assets/g1_wuji/g1_wuji.xml"
    report = _run("bench_anchor.py", "--g1-mjcf", str(embedded), "--sequences", "1",
                  "--repeats", "1", "--sim-seconds", "0.5")  # fmt: skip
    rates = report["retarget_frames_per_cpu_s"]
    assert min(rates["mink_arms_anchor"], rates["ours_full"], rates["ours_streaming"]) > 0
    ratio = report["retarget_ratio"]["full_over_anchor"]
    assert ratio == pytest.approx(rates["ours_full"] / rates["mink_arms_anchor"])
    assert report["sim_x_realtime_cpu"]["ours_tracking"] > 0
    assert report["sim_cost_per_physics_step_us"]["physics"] > 0
    script = str(ROOT / "scripts/bench_anchor.py")
    bad = subprocess.run([sys.executable, script, "--g1-mjcf", "/nonexistent/g1.xml"],
                         capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert bad.returncode != 0 and "no such file" in bad.stderr


@pytest.mark.slow
def test_bench_asr_reports_wer_for_both_lms(tmp_path: Path) -> None:
    from robostar_asr.tts import espeak_available

    if not espeak_available():
        pytest.skip("espeak-ng and sox are not installed (the setup step installs them)")
    # the wheel's acoustic model: the espeak-ng one is covered by tests/asr/test_speaker_model
    report = _run("bench_asr.py", "--n", "2", "--hmm", "en-us", "--workdir", str(tmp_path))
    rows = report["results"]
    assert set(rows) >= {"generic", "adapted", "generic_streamed", "adapted_streamed", "auto",
                         "auto_streamed"}  # fmt: skip
    for row in rows.values():
        assert row["wer"] >= 0.0 and row["rtf"] > 0 and 0 <= row["exact_sentence_rate"] <= 1
    assert report["acoustic_model"] == "en-us (wheel)"
    assert report["n_test"] == 2 and report["lm_text"] == "train+seeds1-12"
    assert report["wer_ratio_streamed"] == pytest.approx(
        rows["adapted_streamed"]["wer"] / max(rows["generic_streamed"]["wer"], 1e-9), abs=1e-3
    )


@pytest.mark.slow
@pytest.mark.slow
def test_bench_soak_accounts_for_every_sentence(tmp_path: Path, ros_env: dict[str, str]) -> None:
    """12 sentences (valid, invalid, overlong, a burst past the queue) through the real graph."""
    from tests.models import tiny_generator_checkpoint

    ckpt = tiny_generator_checkpoint(tmp_path / "gen")
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench_soak.py"), "--n", "12", "--gap", "0.3",
         "--timeout", "300",  # the bench ends and reports what is pending, never hangs
         "-p", f"generator.checkpoint={ckpt}", "-p", f"retarget.checkpoint={ckpt}"],
        capture_output=True, text=True, timeout=600, cwd=ROOT, env=ros_env,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    report = json.loads(out.stdout)
    assert report["published"] == 12 and report["unaccounted"] == 0
    assert report["crashes"] == 0 and report["respawns"] == 0
    rejected = sum(report["rejected"].values())
    assert report["accepted"] + rejected == 12
    assert report["signed"] + sum(report["failed_after_accept"].values()) == report["accepted"]
    assert report["failed_after_first_reference"] == 0
    assert set(report["rss_mib"]) == {"generator", "retarget", "sim"}


@pytest.mark.slow
def test_bench_pace_bounds_the_lag_and_accounts_for_every_sentence(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """A sentence every 0.6 s for 10 s, faster than they can be signed: every sentence is
    signed or DROPPED (with the lag policy's reason), none starts later than max_lag_s."""
    from tests.models import tiny_generator_checkpoint

    ckpt = tiny_generator_checkpoint(tmp_path / "gen")
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench_pace.py"), "--interval", "0.6",
         "--duration", "10", "--settle", "60", "-p", "retarget.max_lag_s=2.0",
         "-p", f"generator.checkpoint={ckpt}", "-p", f"retarget.checkpoint={ckpt}"],
        capture_output=True, text=True, timeout=600, cwd=ROOT, env=ros_env,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    report = json.loads(out.stdout)
    n = report["sentences"]
    assert n["published"] == n["heard"] == n["accepted"] == 17 and n["unaccounted"] == 0
    dropped = sum(n["dropped"].values())
    assert n["signed"] + dropped + sum(n["failed"].values()) == 17
    assert dropped > 0 and all("max_lag_s N" in r for r in n["dropped"])
    # the policy bounds the start it admits a sentence at; decoding and retargeting its first
    # chunk on a loaded machine can stall it by a fraction of a second past that
    assert report["lag_s"]["max"] <= 2.0 + 0.5, report["lag_s"]
    assert report["crashes"] == 0 and report["respawns"] == 0
    assert report["tempo"]["max"] > 1.0


@pytest.mark.slow
def test_bench_generator_times_a_git_revision_against_the_model() -> None:
    """--baseline-rev runs the product as it was at a revision (here HEAD's own code and
    default) in a child process, alternating with the model."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    report = _run("bench_generator.py", "--checkpoint",
                  "src/robostar_generator/assets/default/generator", "--first-frame-only",
                  "--baseline-rev", "HEAD", "--repeats", "2", "--sentences", "2")  # fmt: skip
    rev = report["first_frame_vs_revision"]
    assert rev["baseline_commit"] == head.stdout.strip() and rev["L_M"] == 25
    assert len(rev["sentences"]) == 2 and rev["sentences"][0] != rev["sentences"][1]
    for who in ("baseline", "model"):
        assert rev[f"{who}_time_to_first_final_frame_s"] > 0
        assert rev[f"{who}_cpu_s_to_first_final_frame"] > 0
    assert rev["ratio_wall"] == pytest.approx(
        rev["model_time_to_first_final_frame_s"] / rev["baseline_time_to_first_final_frame_s"]
    )
    bad = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench_generator.py"), "--first-frame-only",
         "--baseline-rev", "no-such-revision-xyz"],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
    )  # fmt: skip
    assert bad.returncode != 0 and "not a revision" in bad.stderr


@pytest.mark.slow
def test_bench_recorder_reports_what_a_sigkill_lost() -> None:
    report = _run("bench_recorder.py", "--trials", "1", "--messages", "100", "--kill-at", "60")
    after, mid = report["trials"]
    assert after["mode"] == "after" and mid["mode"] == "mid"
    assert after["sent"] == 100 and mid["sent"] == 60
    for trial in (after, mid):
        assert trial["prefix"] and trial["files"] == 1 and 0 <= trial["kept"] <= trial["sent"]
    assert after["kept"] >= 95  # killed 0.1 s after the last message: flushed by then


def test_bench_sign_check_times_the_stream_with_and_without_the_check() -> None:
    report = _run("bench_sign_check.py", "--sentences", "2")
    assert report["sentences"] == 2 and report["distractors"] == 30
    for key in ("first_s", "complete_s"):
        assert set(report[key]) == {"off", "on"} and all(v > 0 for v in report[key].values())
    # the check runs on the complete pyramid only: it never makes the stream finish sooner
    assert report["complete_s"]["on"] >= report["first_s"]["on"]


def test_figure_hand_collision_draws_and_counts(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts/figure_hand_collision.py"), "--sentences", "1",
         "--frames", "2", "--out", str(tmp_path / "h.png")],
        capture_output=True, text=True, timeout=600, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert (tmp_path / "h.png").stat().st_size > 10_000
    without, with_ = map(
        float, re.search(r"([\d.]+)% without, ([\d.]+)% with", out.stdout).groups()
    )
    assert without > 10.0 and with_ < without / 10  # the hinges keep the fingers apart
