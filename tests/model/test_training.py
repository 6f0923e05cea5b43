"""Short CPU training runs: the loss falls, checkpoints resume, early stopping, DDP (gloo)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from robostar_generator.model import SignGenerator
from robostar_training import (
    GeneratorTrainConfig,
    Trainer,
    TrainError,
    tokenize_motions,
    validate,
)

from ._helpers import tiny_sign_generator, toy_motions


@pytest.fixture(scope="module")
def toy_data():
    gen = tiny_sign_generator()
    train = tokenize_motions(toy_motions(36, 0), gen.tokenizer, (8, 4, 2, 1), progress=False)
    val = tokenize_motions(toy_motions(12, 1), gen.tokenizer, (8, 4, 2, 1), progress=False)
    return train, val


def _config(tmp_path: Path, **kw) -> GeneratorTrainConfig:
    base = dict(
        out_dir=str(tmp_path / "run"),
        max_updates=10,
        batch_size=6,
        eval_every=5,
        val_metric="loss",
        lr_new=3e-3,
        lr_backbone=3e-3,
        progress=False,
        log_every=5,
    )
    base.update(kw)
    return GeneratorTrainConfig(**base)


@pytest.fixture(scope="module")
def synthsign_data():
    from robostar_data.synth import SynthSign

    # held-out sentences must reuse training words, so a tiny corpus has no validation split
    corpus = SynthSign(0, n_sentences=200, n_oov=2, val_fraction=0.1, test_fraction=0.02)
    tok = tiny_sign_generator().tokenizer
    kw = dict(max_tokens=24, progress=False)  # clips are cut to the tiny model's 24 tokens
    train = tokenize_motions(corpus.split("train")[:30], tok, (8, 4, 2, 1), **kw)
    val = tokenize_motions(corpus.split("val")[:6], tok, (8, 4, 2, 1), **kw)
    return train, val


def test_short_training_on_synthsign_lowers_validation_loss(tmp_path, synthsign_data) -> None:
    train, val = synthsign_data
    assert len(train) >= 24 and len(val) >= 4
    assert max(ex.length for ex in train) == 24  # longer clips were cut to max_tokens
    assert all(
        [len(s["body"]) for s in ex.scales] == [-(-ex.length // d) for d in (8, 4, 2, 1)]
        for ex in train
    )
    gen = tiny_sign_generator()
    before = validate(gen, val, metric="loss")
    summary = Trainer(gen, train, val, _config(tmp_path)).fit()
    after = validate(gen, val, metric="loss")
    assert after.loss < 0.8 * before.loss
    assert summary["step"] == 10 and len(summary["history"]) == 2
    rows = [json.loads(x) for x in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    assert any("loss" in r for r in rows) and any("eval" in r for r in rows)
    best = SignGenerator.load(tmp_path / "run" / "best")
    assert validate(best, val, metric="loss").loss == pytest.approx(summary["best"], rel=1e-4)


def test_validation_by_generation_reports_dtw(toy_data) -> None:
    _, val = toy_data
    res = validate(tiny_sign_generator(), val[:3], metric="dtw_jpe")
    assert res.metric_name == "dtw_jpe_body+hand" and res.metric > 0
    assert {"jpe_body", "jpe_hand", "pa_body", "pa_hand"} <= set(res.details)


def test_resume_continues_from_the_last_state(tmp_path, toy_data) -> None:
    train, val = toy_data
    cfg = _config(tmp_path, max_updates=2, batch_size=2)
    Trainer(tiny_sign_generator(), train, val[:2], cfg).fit()
    cfg = _config(tmp_path, max_updates=3, batch_size=2)
    t = Trainer(tiny_sign_generator(), train, val[:2], cfg)
    assert t.step == 2
    assert t.fit()["step"] == 3


def test_a_resumed_curve_has_each_step_once(tmp_path, toy_data) -> None:
    """Rows a killed run logged after its last checkpoint are logged again on resume, not
    kept twice."""
    train, _ = toy_data
    log = tmp_path / "run" / "log.jsonl"
    Trainer(tiny_sign_generator(), train, [], _config(tmp_path, max_updates=4, log_every=2)).fit()
    with open(log, "a") as f:  # logged at step 6, then killed before its checkpoint
        f.write(json.dumps({"step": 6, "loss": -1.0}) + "\n")
    cfg = _config(tmp_path, max_updates=8, log_every=2)
    Trainer(tiny_sign_generator(), train, [], cfg).fit()
    rows = [json.loads(x) for x in log.read_text().splitlines()]
    assert [r["step"] for r in rows] == [1, 2, 4, 6, 8]
    assert all(r["loss"] > 0 for r in rows)


@pytest.mark.parametrize("offset", [0, 2000])
def test_schedule_offset_moves_the_corruption_ramps_not_the_updates(
    tmp_path, toy_data, offset: int
) -> None:
    """A warm start continues self-conditioning / context corruption where they were."""
    train, _ = toy_data
    gen = tiny_sign_generator()
    seen: list[int] = []
    forward = gen.network.forward

    def spy(*args, **kwargs):
        seen.append(kwargs["step"])
        return forward(*args, **kwargs)

    gen.network.forward = spy
    cfg = _config(tmp_path, max_updates=3, batch_size=2, schedule_offset=offset)
    assert Trainer(gen, train, [], cfg).fit()["step"] == 3
    assert seen == [offset, offset + 1, offset + 2]
    with pytest.raises(TrainError, match="schedule_offset"):
        Trainer(gen, train, [], _config(tmp_path, schedule_offset=-1))


def test_early_stopping_after_patience(tmp_path, toy_data) -> None:
    train, val = toy_data
    cfg = _config(
        tmp_path,
        lr_new=0.0,
        lr_backbone=0.0,
        eval_every=1,
        patience=2,
        max_updates=50,
        grad_accum=2,
        batch_size=2,
    )
    out = Trainer(tiny_sign_generator(), train, val[:4], cfg).fit()
    # lr 0: the first evaluation sets the best, the next two do not improve -> stop at step 3
    assert out["stopped"] and out["step"] == 3


def test_bad_options_raise(toy_data) -> None:
    train, val = toy_data
    with pytest.raises(TrainError, match="empty"):
        Trainer(tiny_sign_generator(), [], val, GeneratorTrainConfig())
    with pytest.raises(TrainError, match="val_metric"):
        Trainer(tiny_sign_generator(), train, val, GeneratorTrainConfig(val_metric="bleu"))


def _ddp_worker(rank: int, out_dir: str) -> None:
    gen = tiny_sign_generator()
    train = tokenize_motions(toy_motions(8, 0), gen.tokenizer, (8, 4, 2, 1), progress=False)
    cfg = GeneratorTrainConfig(
        out_dir=out_dir, max_updates=2, batch_size=2, eval_every=100, progress=False, lr_new=1e-2
    )
    Trainer(gen, train, [], cfg).fit()
    flat = torch.cat([p.detach().flatten() for p in gen.network.parameters()])
    torch.save(flat, Path(out_dir) / f"params{rank}.pt")
    torch.distributed.destroy_process_group()


def test_two_process_gloo_training_keeps_replicas_in_sync(tmp_path) -> None:
    from tests.tokenizer._ddp_utils import run_processes

    run_processes(_ddp_worker, 2, str(tmp_path))
    a, b = (torch.load(tmp_path / f"params{r}.pt") for r in range(2))
    assert torch.equal(a, b)
    assert (tmp_path / "last.pt").is_file()  # rank 0 alone writes


def test_a_split_smaller_than_the_batch_still_trains(tmp_path, toy_data) -> None:
    train, _ = toy_data
    cfg = _config(tmp_path, max_updates=1, batch_size=8)
    assert Trainer(tiny_sign_generator(), train[:3], [], cfg).fit()["step"] == 1
