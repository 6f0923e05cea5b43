"""The ablation study end to end (quick mode on a tiny corpus), its variants and its report."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from robostar_baselines import (
    TABLES,
    VARIANTS,
    BaselineConfigError,
    ModelSize,
    SOKEGenerator,
    Study,
    StudyConfig,
    compression_ratio,
    get_variant,
    load_generator,
    write_report,
)
from robostar_baselines.report import FIGURES
from robostar_generator.assets import DEFAULT_DIR
from robostar_generator.model.retrieval import SEPARATOR

from ._toy import toy_corpus


def _config(tmp_path) -> StudyConfig:
    return StudyConfig.quick(
        out_dir=str(tmp_path / "study"),
        report_dir=str(tmp_path / "report"),
        n_train=8,
        n_test=2,
        max_frames=48,
        tokenizer_updates=3,
        updates=3,
        batch_size=4,
        max_tokens=12,
        sizes={
            "small": ModelSize(16, 1, 2, 32, 16, 1, 2),
            "large": ModelSize(32, 1, 2, 64, 16, 1, 2),
        },
        back_translator=str(DEFAULT_DIR / "backtranslator"),
        progress=False,
    )


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ablate")
    config = _config(tmp)
    study = Study(config, toy_corpus())
    rows = study.run()
    return study, rows, tmp


def test_every_variant_and_tokenizer_has_a_row(done) -> None:
    study, rows, _ = done
    want = {f"{v.name}/seed0" for v in VARIANTS} | {
        "gt/seed0", "lexicon/seed0", "tokenizer_fsq/seed0", "tokenizer_vq/seed0",
    }  # fmt: skip
    assert set(rows) == want
    for v in VARIANTS:
        m = rows[f"{v.name}/seed0"]["metrics"]
        for k in ("pa_body", "pa_hand", "jpe_body", "jpe_hand"):
            assert m[k] > 0.0
        assert 0.0 <= m["dynamic_degree"] <= 1.0 and m["magnitude_ratio"] >= 0.0
        assert len(rows[f"{v.name}/seed0"]["curve"]) >= 2
        ckpt = study.out / rows[f"{v.name}/seed0"]["checkpoint"]
        assert load_generator(ckpt).generate(["hello"])[0].motion.data.shape[1] == 133
    for key, row in rows.items():  # the frozen judge scored every generated row and GT
        if not key.startswith("tokenizer_"):
            assert {"bleu1", "bleu4"} <= set(row["metrics"]), key
            assert 0.0 <= row["metrics"]["bleu4"] <= row["metrics"]["bleu1"] <= 100.0
    gt = rows["gt/seed0"]["metrics"]
    assert 0.7 <= gt["dynamic_degree"] <= 0.9 and gt["magnitude_ratio"] == pytest.approx(1.0)
    assert gt["word_recall"] == 1.0  # the test sentences are made of the dictionary's words
    for v in VARIANTS:  # the columns of the ablation report, for every generated row
        m = rows[f"{v.name}/seed0"]["metrics"]
        assert 0.0 <= m["word_recall"] <= 1.0
        assert m["own_top1"] in (0.0, 0.5, 1.0) and m["own_other_ratio"] > 0.0  # 2 test clips
    lexicon = rows["lexicon/seed0"]["metrics"]  # the dictionary's signs in the written order
    assert lexicon["word_recall"] == 1.0 and lexicon["jpe_body"] > 0.0
    assert rows["tokenizer_vq/seed0"]["metrics"]["compression_ratio"] == pytest.approx(
        rows["tokenizer_fsq/seed0"]["metrics"]["compression_ratio"]
    )


def test_rerun_skips_finished_pairs(done) -> None:
    study, rows, _ = done
    lines = study.store.path.read_text().splitlines()
    again = Study(study.config, toy_corpus()).run()
    assert study.store.path.read_text().splitlines() == lines
    assert again == rows


def test_single_scale_has_one_scale(done) -> None:
    study, _, _ = done
    model, examples = study.build(get_variant("single_scale"), 0)
    assert model.config.divisors == (1,) and model.config.num_scales == 1
    assert all(len(ex.scales) == 1 for ex in examples)
    ours, ex4 = study.build(get_variant("ours"), 0)
    assert ours.config.divisors == (8, 4, 2, 1) and len(ex4[0].scales) == 4


def test_gcc_actually_corrupts_contexts(done) -> None:
    study, _, _ = done
    truth = {p: torch.zeros(4, 50, dtype=torch.long) for p in ("body", "left_hand", "right_hand")}
    pred = {p: torch.ones_like(t) for p, t in truth.items()}
    valid = torch.ones(4, 50, dtype=torch.bool)
    step = study.config.updates  # past every (scaled) warm-up and ramp
    changed = {}
    for name in ("neither", "gcc_only", "sc_only", "ours"):
        model, _ = study.build(get_variant(name), 0)
        corr = model.network.corruption
        g = torch.Generator().manual_seed(0)
        vocab = model.config.vocab_sizes
        out = corr(truth, pred, valid, vocab, step, g)
        changed[name] = sum(int((out[p] != truth[p]).sum()) for p in out)
        assert (corr.p_gcc(step) > 0) == (name in ("gcc_only", "ours"))
        assert (corr.p_sc(step) > 0) == (name in ("sc_only", "ours"))
    assert changed["neither"] == 0
    assert changed["gcc_only"] > 0


def test_vq_variant_and_soke_use_vq_tokens(done) -> None:
    study, _, _ = done
    vq, _ = study.build(get_variant("vq"), 0)
    ours, _ = study.build(get_variant("ours"), 0)
    soke, _ = study.build(get_variant("soke"), 0)
    assert vq.tokenizer.config.quantizer == "vq" and soke.tokenizer.config.quantizer == "vq"
    assert ours.tokenizer.config.quantizer == "fsq"
    assert isinstance(soke, SOKEGenerator)
    assert vq.tokenizer.vocab_sizes == ours.tokenizer.vocab_sizes  # matched compression


def test_retrieval_off_has_no_cues(done) -> None:
    study, _, _ = done
    off, _ = study.build(get_variant("no_retrieval"), 0)
    ours, _ = study.build(get_variant("ours"), 0)
    soke, _ = study.build(get_variant("soke"), 0)
    assert off.cue_list("hello good") == [] and off.prompt("hello good")[1] == []
    # today's recipe: the cues are rows of the decoder's memory, the prompt is the sentence
    assert [w.upper() for w, _ in ours.cue_list("hello good")] == ["HELLO", "GOOD"]
    assert ours.prompt("hello good")[0] == "hello good"
    # SOKE serialises the paper's K = 3 cues of 10 tokens per part into its prompt
    prompt = soke.prompt("hello good")[0]
    assert SEPARATOR in prompt and soke.retriever.tokens_per_part == 10


def test_large_backbone_is_larger(done) -> None:
    _study, rows, _ = done
    assert rows["large/seed0"]["parameters"] > rows["ours/seed0"]["parameters"]


def test_report_structure(done) -> None:
    _study, rows, tmp = done
    path = write_report(rows, tmp / "report", setup={"seeds": [0], "budget": "4 updates"},
                        command="python scripts/ablate.py --quick")  # fmt: skip
    text = path.read_text()
    assert "python scripts/ablate.py --quick" in text and "**seeds**: [0]" in text
    for title, table_rows in TABLES.values():
        assert f"### {title}" in text
        for label, _ in table_rows:
            assert f"| {label} |" in text
    assert text.count("*Check*:") == len(TABLES)
    assert "| GT |" in text and "BLEU-4" in text
    tables = text.split("## Figures")[0].splitlines()
    rows = [r for r in tables if r.startswith("| ") and not r.startswith(("| GT |", "| Variant"))]
    assert rows and not [r for r in rows if "n/a" in r]  # every variant ran
    for f in FIGURES:
        png = tmp / "report" / "figures" / f
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_store_rows_are_json_lines_with_fingerprint(done) -> None:
    study, _, _ = done
    for line in study.store.path.read_text().splitlines():
        row = json.loads(line)
        assert row["fingerprint"] == study.store.fingerprint and "/seed" in row["key"]


def test_bad_options_raise(tmp_path) -> None:
    with pytest.raises(BaselineConfigError, match="unknown variant 'nope'"):
        StudyConfig(variants=("nope",))
    with pytest.raises(BaselineConfigError, match="max_frames"):
        StudyConfig(max_frames=500, max_tokens=60)
    with pytest.raises(BaselineConfigError, match="no checkpoint"):
        StudyConfig(tokenizers={"fsq": str(tmp_path / "missing.pt")})
    with pytest.raises(BaselineConfigError, match="unknown kinds"):
        StudyConfig(tokenizers={"rvq": str(tmp_path)})


def test_a_given_tokenizer_is_used_as_it_is(done, tmp_path, monkeypatch) -> None:
    """``tokenizers={"fsq": path}``: the checkpoint is scored and used, never retrained; its
    content is in the fingerprint; a checkpoint of the other quantizer is refused; a checkpoint
    inside the checkout is recorded relative to it (no machine path in a committed row)."""
    study, _, _ = done
    fsq_path = tmp_path / "fsq.pt"
    study.tokenizer("fsq", 0).save(fsq_path)
    cfg = _config(tmp_path)
    given = Study(replace(cfg, tokenizers={"fsq": str(fsq_path)}), toy_corpus())
    tok = given.tokenizer("fsq", 0)
    assert not (given.out / "tokenizers").exists()  # nothing trained
    clip = toy_corpus().test[0].data[None]
    codes, _ = tok.encode(clip)
    want, _ = study.tokenizer("fsq", 0).encode(clip)
    assert all(np.array_equal(codes[p].numpy(), want[p].numpy()) for p in want)
    row = given.store.get("tokenizer_fsq/seed0")
    assert row["checkpoint"] == str(fsq_path) and row["curve"] == []
    assert given.store.fingerprint != Study(cfg, toy_corpus()).store.fingerprint
    wrong = Study(replace(cfg, out_dir=str(tmp_path / "w"), tokenizers={"vq": str(fsq_path)}),
                  toy_corpus())  # fmt: skip
    with pytest.raises(BaselineConfigError, match="is a fsq tokenizer"):
        wrong.tokenizer("vq", 0)
    monkeypatch.chdir(tmp_path)  # the checkout, as the study script runs from its root
    inside = Study(replace(cfg, out_dir=str(tmp_path / "in"), tokenizers={"fsq": str(fsq_path)}),
                   toy_corpus())  # fmt: skip
    inside.tokenizer("fsq", 0)
    assert inside.store.get("tokenizer_fsq/seed0")["checkpoint"] == "fsq.pt"


def test_schedules_keep_their_shape_over_the_study_budget(done, tmp_path) -> None:
    """SC / GCC lengths are the paper's x updates / schedule_budget (32,000: the default's)."""
    study, _, _ = done
    big = replace(study.config, out_dir=str(tmp_path), updates=8000, schedule_budget=32_000)
    obj = Study(big, toy_corpus()).objective(get_variant("ours"))
    assert (obj.sc_warmup, obj.sc_ramp, obj.gcc_warmup, obj.gcc_ramp) == (500, 1500, 250, 1250)
    assert obj.uncond_prob == big.uncond_prob
    off = Study(big, toy_corpus()).objective(get_variant("neither"))
    assert not off.self_conditioning and not off.context_corruption


def test_compression_ratio_matches_the_paper() -> None:
    ratio = compression_ratio(4, {"body": 96, "left_hand": 192, "right_hand": 192})
    assert ratio == pytest.approx(740.17, abs=0.01)


def test_report_without_a_judge_has_no_bleu_columns(done, tmp_path) -> None:
    _study, rows, _ = done
    stripped = {
        k: r | {"metrics": {m: v for m, v in r["metrics"].items() if not m.startswith("bleu")}}
        for k, r in rows.items()
    }
    text = write_report(stripped, tmp_path / "r", setup={}, command="x").read_text()
    tables = [r for r in text.split("## Figures")[0].splitlines() if r.startswith("| ")]
    assert tables and not [r for r in tables if "BLEU" in r]
    assert not [r for r in tables if "n/a" in r and not r.startswith("| GT |")]


def test_the_report_names_given_tokenizers_by_content_not_by_path(done, tmp_path) -> None:
    from robostar.ablate import tokenizer_description

    study, _, _ = done
    fsq = tmp_path / "fsq.pt"
    study.tokenizer("fsq", 0).save(fsq)
    cfg = replace(study.config, tokenizers={"fsq": str(fsq)})
    text = tokenizer_description(cfg, {"fsq": "default"})
    assert "fsq: the embedded default (sha256 " in text and str(tmp_path) not in text
    assert "trained here: " in text  # the VQ one is trained by the study
    assert "trained here" not in tokenizer_description(
        replace(cfg, tokenizers={"fsq": str(fsq), "vq": str(fsq)}), {"fsq": "default", "vq": "x.pt"}
    )
