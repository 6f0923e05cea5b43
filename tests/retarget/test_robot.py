"""RobotSpec and load_robot: groups, by-name mapping, user MJCFs, MENAGERIE_ROOT, errors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robostar_core.robot import EMBEDDED_MJCF
from robostar_retarget import RetargetConfig, Retargeter, RobotModelError, load_robot
from robostar_retarget.arm import ArmIKConfig


def _user_mjcf(tmp_path, *, drop_joint: str | None = None) -> str:
    """A 'user' model: free-floating pelvis, an extra leg joint first, no keypoint sites."""
    spec = mujoco.MjSpec.from_file(str(EMBEDDED_MJCF))
    pelvis = spec.body("pelvis")
    leg = pelvis.add_body(name="left_hip_pitch_link", pos=[0, 0.06, -0.1])
    leg.add_joint(name="left_hip_pitch_joint", axis=[0, 1, 0], range=[-2.5, 2.8])
    leg.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.03, 0, 0], contype=0, conaffinity=0)
    # move the leg before the waist in the tree so every qpos address shifts
    pelvis.add_freejoint(name="floating_base_joint")
    for s in list(spec.sites):
        if s.name.endswith(("_elbow", "_wrist", "_shoulder")) or "_tip" in s.name:
            spec.delete(s)
    if drop_joint:
        spec.delete(spec.joint(drop_joint))
    for k in list(spec.keys):
        spec.delete(k)
    path = tmp_path / "user_g1.xml"
    path.write_text(spec.to_xml())
    return str(path)


def test_embedded_spec_limits_and_indices():
    model, spec = load_robot()
    assert spec.n == 57 and spec.source == ""
    idx = spec.group_indices("left_arm")
    assert [spec.joint_names[i] for i in idx][3] == "left_elbow_joint"
    assert np.all(spec.lower < spec.upper)
    assert spec.velocity_limits[spec.index("left_wrist_pitch_joint")] == 22.0
    # the hands plan within command_velocity: 0.8 x the slowest finger's vendor maximum
    assert spec.velocity_limits[spec.index("right_finger1_joint2")] == pytest.approx(0.8 * 8.115)
    q = np.full(spec.n, 10.0)
    assert np.all(spec.clamp(q) == spec.upper)
    np.testing.assert_array_equal(spec.from_qpos(spec.to_qpos(spec.lower, model.qpos0)), spec.lower)


def test_unknown_names_raise_named_errors():
    _, spec = load_robot()
    with pytest.raises(RobotModelError, match="left_knee_joint"):
        spec.index("left_knee_joint")
    with pytest.raises(RobotModelError, match="'torso'"):
        spec.group_indices("torso")
    with pytest.raises(RobotModelError, match="'middle'"):
        spec.has_hand("middle")


def test_missing_file_raises_and_names_paths(tmp_path, monkeypatch):
    monkeypatch.setenv("MENAGERIE_ROOT", str(tmp_path))
    with pytest.raises(RobotModelError, match=r"unitree_g1/g1\.xml"):
        load_robot("unitree_g1/g1.xml")


def test_user_mjcf_found_under_menagerie_root_and_mapped_by_name(tmp_path, monkeypatch):
    path = _user_mjcf(tmp_path)
    monkeypatch.setenv("MENAGERIE_ROOT", str(tmp_path))
    model_e, spec_e = load_robot()
    model_u, spec_u = load_robot("user_g1.xml", fix_base=False)
    assert spec_u.source == path
    assert spec_u.joint_names == spec_e.joint_names
    assert model_u.nq == model_e.nq + 8  # free joint (7) + leg joint (1)
    assert not np.array_equal(spec_u.qpos_adr, spec_e.qpos_adr)
    np.testing.assert_allclose(spec_u.lower, spec_e.lower)
    # the missing correspondence sites were re-created at the conventional bodies
    for key in ("left_elbow", "right_wrist", "left_finger2_tip"):
        assert key in spec_u.sites
    for key, value in spec_e.segment_lengths.items():
        assert spec_u.segment_lengths[key] == pytest.approx(value, abs=1e-9)


def test_user_mjcf_retargets_like_the_embedded_model(tmp_path):
    path = _user_mjcf(tmp_path)
    cfg = RetargetConfig(arm=ArmIKConfig(collision_avoidance=False, max_iterations=2))
    rng = np.random.default_rng(0)
    data = (0.2 * rng.standard_normal((6, 133))).astype(np.float32)
    ref = Retargeter(config=cfg).retarget(data)
    model, spec = load_robot(path)  # fix_base: free joint removed
    assert model.nq == 58
    out = Retargeter(spec, model=model, config=cfg).retarget(data)
    assert out.names == ref.names
    np.testing.assert_allclose(out.positions, ref.positions, atol=1e-6)


def test_missing_arm_joint_is_named(tmp_path):
    path = _user_mjcf(tmp_path, drop_joint="right_elbow_joint")
    with pytest.raises(RobotModelError, match="right_elbow_joint"):
        load_robot(path)


def test_model_without_hands_has_empty_hand_groups(tmp_path):
    spec = mujoco.MjSpec.from_file(str(EMBEDDED_MJCF))
    for j in list(spec.joints):
        if "finger" in j.name:
            spec.delete(j)
    for k in list(spec.keys):
        spec.delete(k)
    path = tmp_path / "no_hands.xml"
    path.write_text(spec.to_xml())
    _, s = load_robot(path)
    assert s.groups["left_hand"] == () and not s.has_hand("right")
    assert s.n == 17
    traj = Retargeter(s).retarget(np.zeros((3, 133), np.float32))
    assert traj.positions.shape == (3, 17)
    assert traj.report.hands == {"left": False, "right": False}
