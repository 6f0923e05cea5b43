"""TempoWarp: faster playback at a fixed output rate, chunk by chunk; tempo_cap."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from robostar_retarget.tempo import TempoWarp, tempo_cap


def ramp(k: int, n: int = 2, slope: float = 0.1) -> np.ndarray:
    return np.arange(k)[:, None] * slope * np.ones((1, n))


def warp_all(
    frames: np.ndarray, chunks: list[int], tempo: float, w: TempoWarp | None = None
) -> np.ndarray:
    w = w or TempoWarp()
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


def _disc(centre: tuple[float, float], radius: float):
    """Clearance [m] of 2-D points (the two joints of the test) from a disc."""
    c = np.asarray(centre)
    return lambda q: np.linalg.norm(np.atleast_2d(q) - c, axis=1) - radius


# input path (0,0) -> (1,0) -> (1,1) -> (1,2): a right-angle corner at (1,0); at tempo 1.3 the
# step from (0,0) to the sample at input 1.3, (1, 0.3), cuts the corner 5 cm from a disc the
# input's own path passes 20 cm from
CORNER = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]])


def test_a_corner_cut_close_to_the_other_hand_takes_the_input_frame() -> None:
    plain = warp_all(CORNER, [4], 1.3)
    np.testing.assert_allclose(plain[1], [1.0, 0.3])
    w = TempoWarp(_disc((0.5, 0.3), 0.1), path_margin=0.1)
    out = warp_all(CORNER, [2, 2], 1.3, w)
    np.testing.assert_array_equal(out[1], CORNER[1])  # the corner itself
    assert w.snapped == 1
    np.testing.assert_allclose(out[2], [1.0, 1.3])  # then on at the tempo
    np.testing.assert_array_equal(out[-1], CORNER[-1])
    s = np.linspace(0, 1, 11)[:, None]
    steps = [a + s * (b - a) for a, b in itertools.pairwise(out)]
    assert _disc((0.5, 0.3), 0.1)(np.concatenate(steps)).min() > 0.15  # plain: 0.05
    # never faster than the plain warp: each step at most the tempo's
    assert np.abs(np.diff(out, axis=0)).max() <= 1.3 + 1e-12


def test_the_corner_check_leaves_clear_or_not_clearer_steps_alone() -> None:
    plain = warp_all(CORNER, [4], 1.3)
    far = TempoWarp(_disc((5.0, 5.0), 0.1), path_margin=0.1)
    np.testing.assert_array_equal(warp_all(CORNER, [4], 1.3, far), plain)
    # the disc on the input's path: the corner is no clearer, the step stays
    on_path = TempoWarp(_disc((0.9, 0.0), 0.05), path_margin=0.5)
    np.testing.assert_array_equal(warp_all(CORNER, [4], 1.3, on_path), plain)
    assert far.snapped == on_path.snapped == 0
