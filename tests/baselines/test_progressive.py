"""Progressive-Transformers baseline: MSE falls, counter stopping, save/load, bad input."""

from __future__ import annotations

import random

import numpy as np
import pytest
import torch

from robostar_baselines import (
    BaselineConfigError,
    BaselineInputError,
    BaselineTrainConfig,
    ProgressiveConfig,
    ProgressiveTransformer,
    load_generator,
    train_baseline,
)

from ._toy import tiny_backbone, toy_motions


def _config(**kw) -> ProgressiveConfig:
    base = dict(
        d_model=32, n_layers=1, n_heads=2, d_ff=64, dropout=0.0, max_frames=40,
        backbone=tiny_backbone(),
    )  # fmt: skip
    base.update(kw)
    return ProgressiveConfig(**base)


@pytest.fixture(scope="module")
def motions():
    return toy_motions(16)


def test_training_lowers_the_mse(motions) -> None:
    torch.manual_seed(0)
    pt = ProgressiveTransformer.build(_config(), [m.data for m in motions])
    with torch.no_grad():
        before, _ = pt.loss(motions, random.Random(0))
    train_baseline(
        pt, motions, BaselineTrainConfig(max_updates=25, batch_size=8, lr_new=3e-3,
                                         progress=False)
    )  # fmt: skip
    pt.network.eval()
    with torch.no_grad():
        after, logs = pt.loss(motions, random.Random(0))
    assert float(after) < 0.7 * float(before)
    assert {"frame_mse", "counter_mse"} <= set(logs)


def test_counter_targets_end_at_one(motions) -> None:
    pt = ProgressiveTransformer.build(_config(), [m.data for m in motions])
    frames, lengths = pt.pad([motions[0].data, motions[1].data[:5]])
    assert frames.shape[0] == 2 and lengths.tolist() == [min(len(motions[0].data), 40), 5]
    # frames are z-normalised with the training statistics
    z = pt.normalizer.apply(motions[0].data[:1])
    np.testing.assert_allclose(frames[0, 0].numpy(), z[0], atol=1e-5)


def test_generate_stops_by_counter_or_length(motions) -> None:
    torch.manual_seed(0)
    pt = ProgressiveTransformer.build(_config(stop_counter=1e-6), [m.data for m in motions])
    with torch.no_grad():  # make the counter output always 1: stop after the first frame
        pt.network.out.weight[-1].zero_()
        pt.network.out.bias[-1] = 1.0
    [g] = pt.generate(["hello"])
    assert g.motion.data.shape == (1, 133) and g.length_predicted
    [g] = pt.generate(["hello"], lengths=[7])
    assert g.motion.data.shape == (7, 133) and np.all(np.isfinite(g.motion.data))
    with torch.no_grad():  # counter never reaches the threshold: stops at max_frames
        pt.network.out.bias[-1] = -5.0
    assert pt.generate(["hello"])[0].motion.data.shape == (40, 133)


def test_save_load_round_trip(tmp_path, motions) -> None:
    torch.manual_seed(0)
    pt = ProgressiveTransformer.build(_config(), [m.data for m in motions])
    pt.save(tmp_path / "pt")
    back = load_generator(tmp_path / "pt")
    assert isinstance(back, ProgressiveTransformer)
    a = pt.generate(["good morning"], lengths=[6])[0].motion.data
    b = back.generate(["good morning"], lengths=[6])[0].motion.data
    np.testing.assert_allclose(a, b, atol=1e-5)
    np.testing.assert_allclose(back.normalizer.std, pt.normalizer.std)


def test_bad_input_raises(motions) -> None:
    pt = ProgressiveTransformer.build(_config(), [m.data for m in motions])
    bad = motions[0].data.copy()
    bad[2, 5] = np.nan
    with pytest.raises(BaselineInputError, match="motion 0 holds NaN"):
        pt.pad([bad])
    with pytest.raises(BaselineInputError, match="must be \\(T >= 1, 133\\)"):
        pt.pad([np.zeros((3, 10))])
    with pytest.raises(BaselineInputError, match="lengths\\[0\\]=41"):
        pt.generate(["hello"], lengths=[41])
    with pytest.raises(BaselineConfigError, match="stop_counter"):
        _config(stop_counter=1.5)
    with pytest.raises(BaselineInputError, match="no training motions"):
        ProgressiveTransformer.build(_config(), [])
