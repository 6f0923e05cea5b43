from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from robostar_generator.tokenizer import (
    EmptyBatchError,
    MotionTokenizer,
    ShapeError,
    TokenizerObjective,
    fit_normalizer,
)
from robostar_generator.tokenizer.config import TokenizerConfig
from robostar_generator.tokenizer.metrics import codebook_stats, evaluate_reconstruction
from robostar_training.log import CurveLog
from robostar_training.tokenizer import (
    TokenizerTrainConfig,
    batches_for_epoch,
    collate,
    train_tokenizer,
)

from ._ddp_utils import run_processes
from .conftest import TINY, pad_batch, procedural_motions


def _train_cfg(**kw: object) -> TokenizerTrainConfig:
    base = {"epochs": 4, "batch_size": 8, "lr": 3e-3, "crop_frames": 32, "progress": False}
    return TokenizerTrainConfig(**{**base, **kw})


@pytest.mark.parametrize("quantizer", ["fsq", "vq"])
def test_short_training_reduces_loss(tmp_path: Path, quantizer: str) -> None:
    torch.manual_seed(0)
    train = procedural_motions(16, seed=10)
    val = procedural_motions(4, seed=11)
    cfg = TokenizerConfig(**TINY, quantizer=quantizer)
    torch.manual_seed(0)
    untrained = MotionTokenizer(cfg, fit_normalizer(train)).eval()
    before = evaluate_reconstruction(untrained, val)
    res = train_tokenizer(
        train, val, model_config=cfg, train_config=_train_cfg(epochs=8, lr=1e-2), out_dir=tmp_path
    )
    losses = [h["loss"] for h in res.history]
    assert len(losses) == 8
    assert losses[-1] < 0.8 * losses[0], losses
    assert res.history[-1]["val_norm_mae"] < 0.95 * before["norm_mae"]
    assert res.best_checkpoint.is_file() and res.last_checkpoint.is_file()
    loaded = MotionTokenizer.load(res.best_checkpoint)
    assert loaded.config.quantizer == quantizer
    assert 0 < res.history[-1]["val_utilisation_body"] <= 1


def test_resume_continues_from_last_checkpoint(tmp_path: Path) -> None:
    train = procedural_motions(8, seed=12)
    cfg = TokenizerConfig(**TINY)
    first = train_tokenizer(
        train, None, model_config=cfg, train_config=_train_cfg(epochs=2), out_dir=tmp_path
    )
    assert len(first.history) == 2
    again = train_tokenizer(
        train, None, model_config=cfg, train_config=_train_cfg(epochs=3), out_dir=tmp_path
    )
    assert len(again.history) == 3
    assert again.history[-1]["step"] == 3  # 8 clips / batch 8 = 1 step per epoch
    # the curve (log.jsonl) continues across the resume: one row per epoch, in order
    assert [r["epoch"] for r in CurveLog.read(tmp_path / "log.jsonl")] == [0.0, 1.0, 2.0]
    # the continued run equals one uninterrupted 3-epoch run
    straight = train_tokenizer(
        train,
        None,
        model_config=cfg,
        train_config=_train_cfg(epochs=3),
        out_dir=tmp_path / "straight",
    )
    for (k, a), b in zip(
        again.tokenizer.state_dict().items(), straight.tokenizer.state_dict().values(), strict=True
    ):
        assert torch.allclose(a, b, atol=1e-5), k


def test_max_steps_stops_mid_epoch(tmp_path: Path) -> None:
    train = procedural_motions(24, seed=13)
    res = train_tokenizer(
        train,
        None,
        model_config=TokenizerConfig(**TINY),
        train_config=_train_cfg(max_updates=2),
        out_dir=tmp_path,
    )
    assert res.history[-1]["step"] == 2


def test_collate_and_batches() -> None:
    ms = procedural_motions(3, seed=14, t_min=5, t_max=50)
    data, lengths = collate(ms, crop_frames=16, rng=np.random.default_rng(0))
    assert data.shape[0] == 3 and (lengths <= 16).all() and data.shape[1] == lengths.max()
    with pytest.raises(EmptyBatchError):
        collate([])
    with pytest.raises(ShapeError, match="motion 1"):
        collate([ms[0], np.zeros((0, 133))])
    b0 = batches_for_epoch(10, 3, 0, seed=1, rank=0, world=2)
    b1 = batches_for_epoch(10, 3, 0, seed=1, rank=1, world=2)
    assert len(b0) == len(b1) == 2
    assert set(np.concatenate(b0 + b1)) == set(range(10))
    assert not np.array_equal(
        np.concatenate(b0), np.concatenate(batches_for_epoch(10, 3, 1, seed=1)[:2])
    )


def test_codebook_stats() -> None:
    s = codebook_stats(np.array([0, 1, 2, 3]), 8)
    assert s["utilisation"] == 0.5 and s["perplexity"] == pytest.approx(4.0)
    s = codebook_stats(np.array([5, 5, 5]), 8)
    assert s["used"] == 1 and s["perplexity"] == pytest.approx(1.0)


def _ddp_worker(rank: int, out_dir: str) -> None:
    from robostar_training import distributed

    for quantizer in ("fsq", "vq"):
        torch.manual_seed(0)
        train = procedural_motions(8, seed=20)
        cfg = TokenizerConfig(**TINY, quantizer=quantizer)
        init = MotionTokenizer(cfg).state_dict()
        res = train_tokenizer(
            train,
            None,
            model_config=cfg,
            train_config=_train_cfg(epochs=2, batch_size=4),
            out_dir=Path(out_dir) / quantizer,
            resume=False,
            device="cpu",
        )
        assert distributed.world_size() == 2
        state = {k: v.clone() for k, v in res.tokenizer.state_dict().items()}
        torch.save(
            {"state": state, "init": init, "history": res.history},
            Path(out_dir) / f"{quantizer}_r{rank}.pt",
        )
    distributed.cleanup()


def test_ddp_two_processes_stay_in_sync(tmp_path: Path) -> None:
    """2 CPU processes (gloo): FSQ and VQ (EMA codebook all-reduced) weights stay identical."""
    run_processes(_ddp_worker, 2, str(tmp_path))
    for quantizer in ("fsq", "vq"):
        r0 = torch.load(tmp_path / f"{quantizer}_r0.pt")
        r1 = torch.load(tmp_path / f"{quantizer}_r1.pt")
        changed = 0
        for k in r0["state"]:
            assert torch.allclose(r0["state"][k], r1["state"][k], atol=1e-6), (quantizer, k)
            a, init = r0["state"][k], r0["init"][k]
            if a.is_floating_point() and not torch.equal(a, init):
                changed += 1
        assert changed > 10  # the run trained
        # each rank saw its own shard: 8 clips / 2 ranks / batch 4 = 1 step per epoch
        assert r0["history"][-1]["step"] == 2
        # ranks computed different per-shard losses (different data) yet identical weights
        assert r0["history"][0]["loss"] != r1["history"][0]["loss"]
        assert (tmp_path / quantizer / "last.pt").is_file()


def _trained_start(tmp_path: Path, quantizer: str = "fsq") -> tuple[Path, list[np.ndarray]]:
    """A briefly trained tokenizer checkpoint (the start point) and its training motions."""
    train = procedural_motions(16, seed=20)
    cfg = TokenizerConfig(**TINY, quantizer=quantizer)
    torch.manual_seed(0)
    res = train_tokenizer(
        train, None, model_config=cfg, train_config=_train_cfg(epochs=3), out_dir=tmp_path / "a"
    )
    return res.best_checkpoint, train


@pytest.mark.parametrize(("quantizer", "hold_gate"), [("fsq", False), ("fsq", True), ("vq", True)])
def test_decoder_only_warm_start_keeps_every_token_and_changes_the_decoder(
    tmp_path: Path, quantizer: str, hold_gate: bool
) -> None:
    """Encoders, input projections and the quantizer stay as they are (a VQ codebook takes
    no EMA step), so every clip keeps its tokens; only the decoder side learns."""
    start, train = _trained_start(tmp_path, quantizer=quantizer)
    before = MotionTokenizer.load(start)
    res = train_tokenizer(
        train,
        None,
        # the default size here: the checkpoint's architecture wins (a hold gate is added)
        model_config=TokenizerConfig(hold_gate=hold_gate),
        train_config=_train_cfg(epochs=3, init_from=str(start), decoder_only=True),
        objective=TokenizerObjective(velocity_weight=1.0, velocity_loss="l1"),
        out_dir=tmp_path / "b",
    )
    after = MotionTokenizer.load(res.last_checkpoint)
    # the checkpoint's architecture and statistics, the new loss settings, the start recorded
    assert after.config.width == TINY["width"]
    assert (after.objective.velocity_weight, after.objective.velocity_loss) == (1.0, "l1")
    assert after.config.extra["init_from"]["path"] == str(start)
    np.testing.assert_array_equal(after.normalizer.std, before.normalizer.std)
    data, lengths = pad_batch(train)
    ids_before, _ = before.encode(data, lengths)
    ids_after, _ = after.encode(data, lengths)
    for part in ids_before:
        torch.testing.assert_close(ids_after[part], ids_before[part], rtol=0, atol=0)
    sd_b, sd_a = before.state_dict(), after.state_dict()
    changed = {k for k in sd_b if not torch.equal(sd_b[k], sd_a[k])}
    assert changed, "nothing was trained"
    assert all(".decoder." in k or ".proj_out." in k for k in changed), sorted(changed)
    assert after.config.hold_gate == hold_gate
    gate_keys = [k for k in sd_a if ".gate_out." in k]
    assert len(gate_keys) == (6 if hold_gate else 0)  # weight and bias of three parts


def test_full_warm_start_moves_the_encoder_too(tmp_path: Path) -> None:
    start, train = _trained_start(tmp_path)
    res = train_tokenizer(
        train,
        None,
        model_config=TokenizerConfig(**TINY),
        train_config=_train_cfg(epochs=2, init_from=str(start)),
        out_dir=tmp_path / "b",
    )
    sd_b = MotionTokenizer.load(start).state_dict()
    sd_a = MotionTokenizer.load(res.last_checkpoint).state_dict()
    assert any(not torch.equal(sd_b[k], sd_a[k]) for k in sd_b if ".encoder." in k)


def test_l1_velocity_loss_charges_a_small_jitter_in_proportion(tiny_tokenizer) -> None:
    """On a still hold, a jitter of amplitude a costs ~a under L1 but ~a^2/2 under Smooth-L1."""
    still = [np.zeros((32, 133), dtype=np.float32)]
    out = tiny_tokenizer(*pad_batch(still))
    jitter = 0.01 * torch.tensor([1.0, -1.0]).repeat(16)[None, :, None]  # (1, 32, 1)
    out.recon = out.target + jitter.expand_as(out.target)
    logs = {}
    for kind in ("smooth_l1", "l1"):
        tiny_tokenizer.objective = replace(
            tiny_tokenizer.objective, velocity_weight=1.0, velocity_loss=kind
        )
        logs[kind] = tiny_tokenizer.loss(out)[1]["vel_body"]
    assert logs["l1"] == pytest.approx(0.02, rel=1e-4)  # |+-0.01 - -+0.01|
    assert logs["smooth_l1"] == pytest.approx(0.5 * 0.02**2, rel=1e-3)


def test_hold_penalty_charges_motion_only_where_the_target_holds_still(tiny_tokenizer) -> None:
    """A ramp for 16 frames then a hold: the reconstruction's jitter is charged on the hold
    only, in proportion to its size (L1)."""
    ramp = np.linspace(0.0, 1.0, 16)[:, None] * np.ones((1, 133))
    motion = np.concatenate([ramp, np.ones((16, 133))]).astype(np.float32)
    out = tiny_tokenizer(*pad_batch([motion]))
    tiny_tokenizer.objective = replace(
        tiny_tokenizer.objective, hold_weight=1.0, hold_threshold=5e-3
    )
    jitter = 0.01 * torch.tensor([1.0, -1.0]).repeat(16)[None, :, None]
    moving_only = torch.zeros(1, 32, 1)
    moving_only[:, :15] = jitter[:, :15]  # frames 0-14: every pair it touches is a ramp pair
    charged = {}
    for name, noise in (("everywhere", jitter), ("on the ramp", moving_only)):
        out.recon = out.target + noise.expand_as(out.target)
        charged[name] = tiny_tokenizer.loss(out)[1]["hold_body"]
    assert charged["everywhere"] == pytest.approx(
        0.02, rel=1e-4
    )  # still pairs (15, 16) .. (30, 31)
    assert charged["on the ramp"] == pytest.approx(0.0, abs=1e-7)


def test_speed_loss_charges_a_shrunken_movement_but_not_a_mirrored_one(tiny_tokenizer) -> None:
    ramp = (np.linspace(0.0, 1.0, 32)[:, None] * np.ones((1, 133))).astype(np.float32)
    out = tiny_tokenizer(*pad_batch([ramp]))
    tiny_tokenizer.objective = replace(tiny_tokenizer.objective, speed_weight=1.0)
    target = out.target
    start = target[:, :1]
    hand = target[..., tiny_tokenizer._index("left_hand")]  # (1, 32, 45)
    speed = float(hand.diff(dim=1).norm(dim=-1).mean()) / 45**0.5
    charged = {}
    for name, recon in (
        ("half as far", start + 0.5 * (target - start)),
        ("mirrored", start - (target - start)),
    ):
        out.recon = recon
        charged[name] = tiny_tokenizer.loss(out)[1]["speed_left_hand"]
    assert charged["half as far"] == pytest.approx(0.5 * speed, rel=1e-3)
    assert charged["mirrored"] == pytest.approx(0.0, abs=1e-6)
