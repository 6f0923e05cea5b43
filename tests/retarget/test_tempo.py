"""TempoWarp: faster playback at a fixed output rate, chunk by chunk; tempo_cap."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_retarget.tempo import TempoWarp, tempo_cap


def ramp(k: int, n: int = 2, slope: float = 0.1) -> np.ndarray:
    return np.arange(k)[:, None] * slope * np.ones((1, n))


def warp_all(frames: np.ndarray, chunks: list[int], tempo: float) -> np.ndarray:
    w = TempoWarp()
    out, s = [], 0
    for c in chunks:
        out.append(w.push(frames[s : s + c], tempo))
        s += c
    out.append(w.finish())
    return np.vstack([o for o in out if len(o)])


def test_tempo_one_is_the_identity() -> None:
    q = np.random.default_rng(0).normal(size=(37, 3))
    np.testing.assert_array_equal(warp_all(q, [5, 1, 20, 11], 1.0), q)


@pytest.mark.parametrize("tempo", [1.1, 1.25, 1.3, 2.0])
def test_faster_tempo_shortens_and_keeps_the_ends(tempo: float) -> None:
    q = ramp(49)  # 48 intervals
    out = warp_all(q, [7, 13, 29], tempo)
    np.testing.assert_array_equal(out[0], q[0])
    np.testing.assert_array_equal(out[-1], q[-1])  # ends on its own last pose
    assert len(out) == int(np.floor(48 / tempo)) + 1 + (48 / tempo % 1 > 1e-9)
    steps = np.diff(out[:-1, 0])  # a linear ramp is sampled every `tempo` input frames
    np.testing.assert_allclose(steps, 0.1 * tempo, atol=1e-12)


def test_chunking_does_not_change_the_result() -> None:
    q = np.random.default_rng(1).normal(size=(60, 4))
    whole = warp_all(q, [60], 1.3)
    for chunks in ([1] * 60, [3, 17, 40], [59, 1]):
        np.testing.assert_allclose(warp_all(q, chunks, 1.3), whole, atol=1e-12)


def test_speeds_scale_with_the_tempo_at_most() -> None:
    rng = np.random.default_rng(2)
    q = np.cumsum(rng.normal(scale=0.05, size=(80, 5)), axis=0)
    base = np.abs(np.diff(q, axis=0)).max()
    out = warp_all(q, [10, 30, 40], 1.3)
    assert np.abs(np.diff(out, axis=0)).max() <= 1.3 * base + 1e-12


def test_bad_tempo_raises() -> None:
    with pytest.raises(ValueError, match="tempo"):
        TempoWarp().push(ramp(3), 0.9)
    with pytest.raises(ValueError, match="tempo"):
        TempoWarp().push(ramp(3), float("nan"))


def test_tempo_cap_is_the_speed_headroom() -> None:
    q = ramp(10, n=2, slope=0.1)  # 0.1 rad per frame = 2.4 rad/s at 24 fps
    limits = np.array([3.6, 4.8])
    assert tempo_cap(q, 24.0, limits) == pytest.approx(1.5)
    # the step into the chunk counts
    assert tempo_cap(q, 24.0, limits, previous=np.array([-0.2, 0.0])) == pytest.approx(0.75)
    assert tempo_cap(np.zeros((5, 2)), 24.0, limits) == float("inf")  # nothing moves
