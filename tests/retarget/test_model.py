"""The embedded G1 + Wuji MJCF: structure, numbers from the notes, FK, stable simulation."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from robostar_core.robot import EMBEDDED_MJCF
from robostar_retarget.hand import HandModel
from robostar_retarget.robot import arm_joint_names, hand_joint_names, load_robot

SCENE = EMBEDDED_MJCF.parent / "scene.xml"


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def test_joint_names_order_and_count(robot):
    model, spec = robot
    names = [model.joint(i).name for i in range(model.njnt)]
    expected = [
        "waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
        *arm_joint_names("left"), *hand_joint_names("left"),
        *arm_joint_names("right"), *hand_joint_names("right"),
    ]  # fmt: skip
    assert names == expected
    assert model.nq == model.nv == 57
    assert {g: len(v) for g, v in spec.groups.items()} == {
        "waist": 3, "left_arm": 7, "right_arm": 7, "left_hand": 20, "right_hand": 20,
    }  # fmt: skip


@pytest.mark.parametrize(
    ("joint", "lo", "hi", "torque"),
    [
        ("waist_yaw_joint", -2.618, 2.618, 88.0),
        ("waist_roll_joint", -0.52, 0.52, 50.0),
        ("left_shoulder_roll_joint", -1.5882, 2.2515, 25.0),
        ("right_shoulder_roll_joint", -2.2515, 1.5882, 25.0),
        ("left_elbow_joint", -1.0472, 2.0944, 25.0),
        ("right_wrist_roll_joint", -1.97222, 1.97222, 25.0),
        ("left_wrist_pitch_joint", -1.61443, 1.61443, 5.0),
        ("right_wrist_yaw_joint", -1.61443, 1.61443, 5.0),
        ("right_finger1_joint1", 0.0475, 1.6033, 0.4452),
        ("left_finger3_joint1", -0.1644, 1.5516, 0.6494),
        ("right_finger5_joint3", -0.4768, 1.549, 0.2384),
    ],
)
def test_ranges_and_torque_limits_from_the_notes(robot, joint, lo, hi, torque):
    model, spec = robot
    j = model.joint(joint)
    np.testing.assert_allclose(j.range, [lo, hi], atol=1e-9)
    np.testing.assert_allclose(model.jnt_actfrcrange[j.id], [-torque, torque], atol=1e-9)
    assert spec.torque_limits[spec.index(joint)] == pytest.approx(torque)
    assert spec.lower[spec.index(joint)] == pytest.approx(lo)


def test_wrist_yaw_link_at_zero_pose_matches_menagerie(robot):
    # computed by FK from MuJoCo Menagerie unitree_g1: *_wrist_yaw_link at (0.1998, +-0.1487,
    # 0.8882) with pelvis at 0.793
    model, _ = robot
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(
        data.body("left_wrist_yaw_link").xpos, [0.1998, 0.1487, 0.8882], atol=1e-3
    )
    np.testing.assert_allclose(
        data.body("right_wrist_yaw_link").xpos, [0.1998, -0.1487, 0.8882], atol=1e-3
    )
    # palm mount: palm origin 0.0911 m along the wrist's +x, palm +z along wrist +x
    R_w = data.body("right_wrist_yaw_link").xmat.reshape(3, 3)
    R_p = data.body("right_palm_link").xmat.reshape(3, 3)
    np.testing.assert_allclose(R_p[:, 2], R_w[:, 0], atol=1e-6)
    d = data.body("right_palm_link").xpos - data.body("right_wrist_yaw_link").xpos
    np.testing.assert_allclose(R_w.T @ d, [0.0911, 0, 0], atol=1e-9)


def test_spec_segment_lengths_match_site_fk(robot):
    model, spec = robot
    data = mujoco.MjData(model)
    data.qpos[:] = spec.to_qpos(spec.clamp(np.zeros(spec.n)), model.qpos0)
    mujoco.mj_kinematics(model, data)
    for side in ("left", "right"):
        s, e, w = (data.site(f"{side}_{k}").xpos for k in ("shoulder", "elbow", "wrist"))
        assert spec.segment_lengths[f"{side}_upper_arm"] == pytest.approx(np.linalg.norm(e - s))
        assert spec.segment_lengths[f"{side}_forearm"] == pytest.approx(np.linalg.norm(w - e))
    # G1 forearm: elbow -> wrist roll (0.1, ., -0.01) -> +0.038 -> +0.046 along x
    assert spec.segment_lengths["left_forearm"] == pytest.approx(
        np.linalg.norm([0.184, 0.00188791, -0.01]), abs=1e-6
    )


@pytest.mark.parametrize("side", ["left", "right"])
def test_hand_fk_matches_mujoco(robot, side):
    model, spec = robot
    hm = HandModel(model, spec, side)
    rng = np.random.default_rng(1)
    data = mujoco.MjData(model)
    for _ in range(3):
        q = rng.uniform(hm.lower, hm.upper)
        full = spec.clamp(np.zeros(spec.n))
        full[spec.group_indices(f"{side}_hand")] = q
        data.qpos[:] = spec.to_qpos(full, model.qpos0)
        mujoco.mj_kinematics(model, data)
        R, p = data.xmat[hm.palm_body].reshape(3, 3), data.xpos[hm.palm_body]
        pts = hm.forward(q[None])["points"][0]
        for f in range(1, 6):
            tip = R.T @ (data.site(f"{side}_finger{f}_tip").xpos - p)
            pip = R.T @ (data.body(f"{side}_finger{f}_link3").xpos - p)
            np.testing.assert_allclose(pts[f - 1, 3], tip, atol=1e-10)
            np.testing.assert_allclose(pts[f - 1, 1], pip, atol=1e-10)


def test_left_hand_is_the_mirror_of_the_right(robot):
    model, spec = robot
    left, right = HandModel(model, spec, "left"), HandModel(model, spec, "right")
    q = np.random.default_rng(2).uniform(right.lower, right.upper)[None]
    pl, pr = left.forward(q)["points"], right.forward(q)["points"]
    np.testing.assert_allclose(pl, pr * np.array([1.0, -1.0, 1.0]), atol=1e-12)
    np.testing.assert_array_equal(left.lower, right.lower)


def test_generator_reproduces_the_committed_xml(tmp_path):
    script = EMBEDDED_MJCF.parent / "build_g1_wuji.py"
    code = (
        "import importlib.util, sys;"
        f"s = importlib.util.spec_from_file_location('b', {str(script)!r});"
        "m = importlib.util.module_from_spec(s); s.loader.exec_module(m);"
        "sys.stdout.write(m.build())"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == EMBEDDED_MJCF.read_text()


def test_scene_steps_one_second_under_noisy_pd_without_warnings():
    model = mujoco.MjModel.from_xml_path(str(SCENE))
    _, spec = load_robot()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(0)
    dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in spec.joint_names])
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in spec.joint_names])
    tau_max = spec.torque_limits
    kp = np.where(tau_max > 1.0, 60.0, 0.6)  # [N m/rad] G1 joints / fingers
    kd = np.where(tau_max > 1.0, 2.0, 0.01)
    q_ref = spec.clamp(rng.uniform(-0.3, 0.3, spec.n) + 0.3)
    for _ in range(int(1.0 / model.opt.timestep)):
        q, qd = data.qpos[qadr], data.qvel[dof]
        tau = kp * (q_ref - q) - kd * qd + rng.normal(0, 0.05, spec.n) * tau_max
        data.qfrc_applied[dof] = np.clip(tau, -tau_max, tau_max)
        mujoco.mj_step(model, data)
    warnings = {
        mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number
    }
    assert warnings == {}
    assert np.isfinite(data.qpos).all()
