"""robostar evaluate end to end on a tiny split (the data loader is swapped for a fixture)."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest
import torch

from robostar_core.motion.motion import Motion
from robostar_generator.tokenizer import MotionTokenizer, TokenizerConfig
from tests.eval._motions import motion_set


@pytest.fixture
def evaluate(monkeypatch):
    mod = importlib.import_module("robostar.evaluate")
    splits = {
        s: [
            Motion(x, fps=24.0, text=f"{s} sentence {i}", name=f"{s}_{i}")
            for i, x in enumerate(motion_set(seed, 4, 20, 36))
        ]
        for s, seed in (("train", 40), ("test", 41))
    }
    monkeypatch.setattr(mod, "_load_split", lambda args, split: splits[split])
    from robostar_eval.word_recall import WordRecall

    test = splits["test"]
    signs = {"ALPHA": test[0].data[4:16], "BETA": test[1].data[4:16]}
    words = {test[0].text: ["ALPHA"], test[1].text: ["BETA"]}
    recall = WordRecall(signs, lambda text: words.get(text, []), tolerance=0)
    monkeypatch.setattr(mod, "word_recall_metric", lambda args: recall)
    return mod, splits


def test_cli_prints_table_and_writes_json(evaluate, tmp_path, capsys) -> None:
    mod, splits = evaluate
    preds = tmp_path / "preds"
    preds.mkdir()
    for m in splits["test"]:
        np.savez(preds / f"{m.name}.npz", motion=np.repeat(m.data[:1], m.n_frames, axis=0))
    torch.manual_seed(0)
    tok_path = tmp_path / "tok.pt"
    MotionTokenizer(TokenizerConfig(width=8, latent_dim=8, depth=1)).save(tok_path)
    emb = tmp_path / "emb.json"
    emb.write_text(json.dumps({"tracking_rmse": {"mean": 0.1, "std": 0.0}, "sequences": 4}))
    out = tmp_path / "res.json"
    rc = mod.main([
        "--synth", "--method", f"Still={preds}", "--tokenizer-recon", f"Recon={tok_path}",
        "--embodiment", f"Still={emb}", "--cache-dir", str(tmp_path / "cache"),
        "--json", str(out), "--markdown", str(tmp_path / "t.md"), "--details",
    ])  # fmt: skip
    assert rc == 0
    table = capsys.readouterr().out
    assert "| GT |" in table and "| Still |" in table and "| Recon |" in table
    assert "tracking_rmse" in table and "B-1" not in table  # no back-translator given
    res = json.loads(out.read_text())
    assert res["n_sequences"] == 4
    assert res["methods"]["Still"]["freeze_tail"] == 1.0
    assert res["methods"]["Still"]["dynamic_degree"] == 0.0
    assert res["gt"]["magnitude_ratio"] == pytest.approx(1.0)
    assert res["gt"]["word_recall"] == 1.0  # each sign is cut from its own sentence
    assert 0.0 <= res["methods"]["Still"]["word_recall"] <= 1.0
    assert "Words ↑" in table
    assert len(res["details"]["Recon"]["geometry_per_sequence"]["pa/body"]) == 4
    assert (tmp_path / "t.md").read_text().strip() == table.strip()


def test_cli_needs_a_data_source(evaluate) -> None:
    mod, _ = evaluate
    with pytest.raises(SystemExit):
        mod.main(["--split", "test"])


def test_embodiment_json_forms(evaluate) -> None:
    mod, _ = evaluate
    got = mod.embodiment_metrics({"a": 1.5, "b": {"mean": 2.0, "std": 1.0}, "frames": 9, "c": "x"})
    assert got == {"a": 1.5, "b": 2.0}


def test_checkpoint_rows_decode_with_their_own_guidance(evaluate, tmp_path, monkeypatch) -> None:
    """The same checkpoint under two names: each row decodes with its --method-guidance (the
    others with the checkpoint's own sampling); a guidance for an unknown row is an error."""
    from tests.models import tiny_generator_checkpoint

    mod, _ = evaluate
    ckpt = tiny_generator_checkpoint(tmp_path / "gen")
    seen = {}

    spelled = []

    def fake_generate(path, texts, *, device, progress, sampling, product, sign_check):
        seen[len(seen)] = sampling
        spelled.append((product, sign_check))
        return [np.zeros((24, 133), np.float32) for _ in texts]

    monkeypatch.setattr(mod, "generate_predictions", fake_generate)
    args = ["--synth", "--method", f"A={ckpt}", "--method", f"B={ckpt}",
            "--cache-dir", str(tmp_path / "cache"), "--json", str(tmp_path / "r.json")]  # fmt: skip
    assert mod.main([*args, "--method-guidance", "B=2.5"]) == 0
    assert seen[0] is None and seen[1].guidance == 2.5 and seen[1].temperature == 0.0
    off = (False, False)
    assert spelled == [off, off]  # the model reads the whole sentence unless asked
    assert mod.main([*args, "--product"]) == 0
    assert spelled[2:] == [(True, False), (True, False)]  # all methods
    assert mod.main([*args, "--product", "B", "--sign-check", "A"]) == 0
    assert spelled[4:] == [(False, True), (True, False)]  # the named ones
    with pytest.raises(SystemExit, match="unknown methods"):
        mod.main([*args, "--method-guidance", "C=2"])


def test_threads_apply_during_the_run_and_are_restored(evaluate, monkeypatch) -> None:
    mod, _ = evaluate
    seen: list[int] = []
    monkeypatch.setattr(mod, "_evaluate", lambda args: seen.append(torch.get_num_threads()) or 0)
    before = torch.get_num_threads()
    assert mod.main(["--synth", "--threads", "1"]) == 0 and seen == [1]
    assert torch.get_num_threads() == before
    mod.main(["--synth", "--threads", "0"])  # 0: torch's own setting, untouched
    assert seen[-1] == before
