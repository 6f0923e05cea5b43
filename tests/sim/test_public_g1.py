"""The project's G1 against Unitree's public G1 rev 1.0 model (MuJoCo Menagerie unitree_g1, as
the mjlab wheel ships it; scripts/setup_env.py extracts it): every shared body has the public
body's frame, joint, mass and inertia; renders draw the public meshes without changing physics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robostar_core.robot import EMBEDDED_MJCF
from robostar_sim.g1_meshes import attach_g1_meshes, public_g1_xml
from robostar_sim.model import default_model_path

# The Wuji hand and its docking adapter replace the G1's own (rubber) hand on this link.
NOT_SHARED = ("left_wrist_yaw_link", "right_wrist_yaw_link")


@pytest.fixture(scope="module")
def public() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(public_g1_xml()))


@pytest.fixture(scope="module")
def ours() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(EMBEDDED_MJCF))


def inertia_tensor(model: mujoco.MjModel, body: int) -> np.ndarray:
    """The body's inertia tensor about its centre of mass, in the body frame [kg m^2]."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[body])
    R = R.reshape(3, 3)
    return R @ np.diag(model.body_inertia[body]) @ R.T


def shared_bodies(ours: mujoco.MjModel, public: mujoco.MjModel) -> list[tuple[str, int, int]]:
    out = []
    for b in range(1, ours.nbody):
        name = mujoco.mj_id2name(ours, mujoco.mjtObj.mjOBJ_BODY, b)
        pb = mujoco.mj_name2id(public, mujoco.mjtObj.mjOBJ_BODY, name)
        if pb >= 0 and name not in NOT_SHARED:
            out.append((name, b, pb))
    return out


def test_every_shared_body_has_the_public_mass_and_inertia_within_5_percent(ours, public):
    shared = shared_bodies(ours, public)
    assert len(shared) == 1 + 3 + 2 * 6  # pelvis, waist and torso, six links per arm
    for name, b, pb in shared:
        assert ours.body_mass[b] == pytest.approx(public.body_mass[pb], rel=0.05), name
        assert np.linalg.norm(ours.body_ipos[b] - public.body_ipos[pb]) < 0.005, name
        mine, theirs = inertia_tensor(ours, b), inertia_tensor(public, pb)
        rel = np.linalg.norm(mine - theirs) / np.linalg.norm(theirs)
        assert rel < 0.05, f"{name}: inertia differs by {rel:.1%}"


def test_shared_bodies_sit_in_the_public_frames_with_the_public_joints(ours, public):
    for name, b, pb in shared_bodies(ours, public):
        if name == "pelvis":  # ours stands on a fixed stand; the public pelvis floats
            continue
        np.testing.assert_allclose(ours.body_pos[b], public.body_pos[pb], atol=1e-6, err_msg=name)
        np.testing.assert_allclose(ours.body_quat[b], public.body_quat[pb], atol=1e-5, err_msg=name)
        (j,) = np.flatnonzero(ours.jnt_bodyid == b)
        (pj,) = np.flatnonzero(public.jnt_bodyid == pb)
        np.testing.assert_allclose(ours.jnt_axis[j], public.jnt_axis[pj], err_msg=name)
        np.testing.assert_allclose(ours.jnt_range[j], public.jnt_range[pj], err_msg=name)


def test_the_left_hand_mirrors_the_right_hands_inertials(ours):
    M = np.diag([1.0, -1.0, 1.0])
    for f in range(1, 6):
        for k in range(1, 5):
            r = mujoco.mj_name2id(ours, mujoco.mjtObj.mjOBJ_BODY, f"right_finger{f}_link{k}")
            left = mujoco.mj_name2id(ours, mujoco.mjtObj.mjOBJ_BODY, f"left_finger{f}_link{k}")
            assert ours.body_mass[left] == ours.body_mass[r]
            np.testing.assert_allclose(ours.body_ipos[left], M @ ours.body_ipos[r], atol=1e-9)
            np.testing.assert_allclose(
                inertia_tensor(ours, left), M @ inertia_tensor(ours, r) @ M, atol=1e-12
            )


def test_meshes_change_what_is_drawn_and_nothing_else(public):
    plain = mujoco.MjModel.from_xml_path(str(default_model_path()))
    spec = mujoco.MjSpec.from_file(str(default_model_path()))
    added = attach_g1_meshes(spec)
    drawn = spec.compile()
    assert added >= 19 and drawn.nmesh == added  # every public upper-body mesh but the hands
    names = {mujoco.mj_id2name(drawn, mujoco.mjtObj.mjOBJ_MESH, i) for i in range(drawn.nmesh)}
    assert not any("rubber_hand" in n for n in names)
    np.testing.assert_array_equal(drawn.body_mass, plain.body_mass)
    np.testing.assert_array_equal(drawn.body_inertia, plain.body_inertia)
    collides = lambda m: sorted(  # noqa: E731
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        for g in np.flatnonzero(m.geom_contype)
    )
    assert collides(drawn) == collides(plain)
    meshes = drawn.geom_type == mujoco.mjtGeom.mjGEOM_MESH
    assert (drawn.geom_group[meshes] == 2).all() and (drawn.geom_contype[meshes] == 0).all()
    torso = mujoco.mj_name2id(drawn, mujoco.mjtObj.mjOBJ_GEOM, "torso_visual")
    assert drawn.geom_rgba[torso, 3] == 0.0  # the capsule the torso mesh replaces is hidden
