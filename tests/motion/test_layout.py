import numpy as np
import pytest

from robostar_core.motion import layout


def test_part_slices_cover_every_dim_once():
    all_ix = np.concatenate([layout.PART_INDICES[p] for p in layout.PARTS])
    assert sorted(all_ix.tolist()) == list(range(layout.DIM))
    assert layout.PART_DIMS == {"body": 43, "left_hand": 45, "right_hand": 45}


def test_split_join_round_trip():
    x = np.random.default_rng(0).normal(size=(7, 133)).astype(np.float32)
    parts = layout.split_parts(x)
    np.testing.assert_array_equal(parts["left_hand"], x[:, 30:75])
    np.testing.assert_array_equal(parts["body"][:, 30:], x[:, 120:133])
    np.testing.assert_array_equal(layout.join_parts(parts), x)


def test_smplx_params_round_trip():
    x = np.random.default_rng(1).normal(size=(5, 133)).astype(np.float32)
    p = layout.to_smplx_params(x)
    assert np.all(p["body_pose"][:, :33] == 0)
    y = layout.from_smplx_params(
        body_pose=p["body_pose"],
        lhand_pose=p["lhand_pose"],
        rhand_pose=p["rhand_pose"],
        jaw_pose=p["jaw_pose"],
        expression=p["expression"],
    )
    np.testing.assert_array_equal(x, y)


def test_wrong_dim_raises():
    with pytest.raises(ValueError, match="133"):
        layout.split_parts(np.zeros((3, 132)))
