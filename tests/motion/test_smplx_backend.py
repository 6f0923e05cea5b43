"""SmplxSkeleton against a synthetic SMPL-X model file built to equal the built-in skeleton.

The fake model (written in smplx's npz format) has the built-in rest joints, no shape/pose
correctives, MANO hand means equal to ``BUILTIN_HAND_MEAN`` and landmark vertices rigidly
skinned to their joints at the built-in landmark positions, so both backends must agree.
"""

import numpy as np
import pytest

pytest.importorskip("torch")
smplx = pytest.importorskip("smplx")

from robostar.smplx_skeleton import SmplxSkeleton  # noqa: E402
from robostar_core.motion import layout  # noqa: E402
from robostar_core.motion.errors import SkeletonModelError  # noqa: E402
from robostar_core.motion.fk import LANDMARKS, BuiltinSkeleton  # noqa: E402
from robostar_core.motion.hand import BUILTIN_HAND_MEAN  # noqa: E402
from robostar_core.motion.skeleton_rest import (  # noqa: E402
    SMPLX_JOINT_NAMES,
    SMPLX_PARENTS,
    SMPLX_REST_JOINTS,
)

_VIDS = smplx.vertex_ids.vertex_ids["smplx"]
_LANDMARK_VERTEX = {
    "nose": _VIDS["nose"],
    "right_eye": _VIDS["reye"],
    "left_eye": _VIDS["leye"],
    "right_ear": _VIDS["rear"],
    "left_ear": _VIDS["lear"],
    **{f"left_{f}_tip": _VIDS[f"l{f}"] for f in ("thumb", "index", "middle", "ring", "pinky")},
    **{f"right_{f}_tip": _VIDS[f"r{f}"] for f in ("thumb", "index", "middle", "ring", "pinky")},
}


def _write_fake_model(folder):
    V = 10475
    rng = np.random.default_rng(0)
    v = rng.normal(0, 0.1, (V, 3))
    weights = np.zeros((V, 55))
    weights[:, 0] = 1.0
    joint_vertex = np.arange(10000, 10055)
    v[joint_vertex] = SMPLX_REST_JOINTS
    J_reg = np.zeros((55, V))
    J_reg[np.arange(55), joint_vertex] = 1.0
    for name, vid in _LANDMARK_VERTEX.items():
        parent, pos = LANDMARKS[name]
        v[vid] = pos
        weights[vid] = 0.0
        weights[vid, SMPLX_JOINT_NAMES.index(parent)] = 1.0
    kintree = np.array([[4294967295, *SMPLX_PARENTS[1:]], list(range(55))], dtype=np.int64)
    np.savez(
        folder / "SMPLX_NEUTRAL.npz",
        v_template=v,
        shapedirs=np.zeros((V, 3, 20)),
        posedirs=np.zeros((V, 3, 486)),
        J_regressor=J_reg,
        weights=weights,
        kintree_table=kintree,
        f=np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64),
        hands_componentsl=np.eye(45),
        hands_componentsr=np.eye(45),
        hands_meanl=BUILTIN_HAND_MEAN["left"],
        hands_meanr=BUILTIN_HAND_MEAN["right"],
        lmk_faces_idx=np.zeros(51, dtype=np.int64),
        lmk_bary_coords=np.full((51, 3), 1 / 3),
    )


def test_smplx_backend_matches_builtin_on_matching_model(tmp_path):
    _write_fake_model(tmp_path)
    sk = SmplxSkeleton(tmp_path, batch_size=7)
    x = np.random.default_rng(1).normal(0, 0.5, (16, layout.DIM)).astype(np.float32)
    a = sk.forward(x)
    b = BuiltinSkeleton().forward(x)
    assert a.names == b.names
    np.testing.assert_allclose(a.positions, b.positions, atol=2e-5)
    np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-5)
    np.testing.assert_allclose(a.metric_body(), b.metric_body(), atol=2e-5)


def test_smplx_backend_missing_files(tmp_path):
    with pytest.raises(SkeletonModelError, match="SMPLX_NEUTRAL"):
        SmplxSkeleton(tmp_path)
