import numpy as np
import pytest

from robostar_core.motion import (
    EmptyMotionError,
    InvalidFpsError,
    Motion,
    MotionShapeError,
    NonFiniteMotionError,
)


def test_motion_converts_to_float32_and_reports_duration():
    m = Motion(np.zeros((48, 133), dtype=np.float64), fps=24, text="hello", name="a")
    assert m.data.dtype == np.float32
    assert m.n_frames == 48 and len(m) == 48
    assert m.duration == pytest.approx(2.0)
    assert m.parts()["right_hand"].shape == (48, 45)


@pytest.mark.parametrize("shape", [(10, 132), (10,), (2, 10, 133)])
def test_wrong_shape_raises(shape):
    with pytest.raises(MotionShapeError, match=r"\(T, 133\)"):
        Motion(np.zeros(shape))


def test_empty_raises():
    with pytest.raises(EmptyMotionError):
        Motion(np.zeros((0, 133)))


def test_nan_raises_and_names_frame():
    x = np.zeros((5, 133))
    x[3, 7] = np.nan
    with pytest.raises(NonFiniteMotionError, match="frame 3, dim 7"):
        Motion(x, name="clip1")


@pytest.mark.parametrize("fps", [0, -24, float("nan"), float("inf"), "abc"])
def test_bad_fps_raises(fps):
    with pytest.raises(InvalidFpsError):
        Motion(np.zeros((2, 133)), fps=fps)


def test_equality():
    a = Motion(np.ones((2, 133)), fps=24, text="t")
    assert a == Motion(np.ones((2, 133)), fps=24, text="t")
    assert a != Motion(np.ones((2, 133)), fps=30, text="t")
