"""build_sim_model: motors named after joints, torque limits, armature, fixed base, errors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robostar_sim.exceptions import ConfigError, MissingTorqueLimitError, UnknownJointError
from robostar_sim.joints import DEFAULT_GAINS, group_of
from robostar_sim.model import SimModelConfig, build_sim_model, default_model_path

ARM_XML = """<mujoco><compiler angle="radian" autolimits="true"/><worldbody><body name="pelvis">
<freejoint name="root"/><geom size="0.05" mass="1"/>
<body name="left_elbow_link"><joint name="left_elbow_joint" axis="0 1 0" range="-1 2"
  {frc}/><geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
</body></body></worldbody>
<actuator><position joint="left_elbow_joint" kp="500"/></actuator>
<keyframe><key qpos="0 0 0 1 0 0 0 0.3"/></keyframe></mujoco>"""


def test_one_motor_per_joint_named_after_it_with_the_torque_limit(test_sim_model) -> None:
    m = test_sim_model.model
    assert m.nu == len(test_sim_model.names) == 57
    for i, name in enumerate(test_sim_model.names):
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) == name
        jid = m.actuator_trnid[i, 0]
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, jid) == name
        assert m.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_FIXED
        assert m.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_NONE  # a motor, not a servo
        lim = test_sim_model.torque_limit[i]
        np.testing.assert_allclose(m.actuator_ctrlrange[i], [-lim, lim])
        assert m.actuator_ctrllimited[i]
        assert m.dof_armature[m.jnt_dofadr[jid]] >= DEFAULT_GAINS[group_of(name)].min_armature
    i = test_sim_model.index("left_wrist_pitch_joint")
    assert test_sim_model.torque_limit[i] == 5.0
    assert test_sim_model.torque_limit[test_sim_model.index("right_finger1_joint1")] == 0.4452


def test_free_joint_removed_and_existing_actuators_replaced() -> None:
    sm = build_sim_model(mujoco.MjSpec.from_string(ARM_XML.format(frc='actuatorfrcrange="-7 7"')))
    assert sm.model.njnt == 1 and sm.model.nq == 1  # no free joint left
    assert sm.model.nu == 1 and sm.model.nkey == 0
    assert sm.names == ("left_elbow_joint",)
    np.testing.assert_allclose(sm.torque_limit, [7.0])
    np.testing.assert_allclose([sm.lower[0], sm.upper[0]], [-1.0, 2.0])
    assert sm.model.opt.timestep == SimModelConfig().timestep


def test_floating_base_kept_when_asked() -> None:
    spec = mujoco.MjSpec.from_string(ARM_XML.format(frc=""))
    sm = build_sim_model(spec, config=SimModelConfig(fixed_base=False))
    assert sm.model.nq == 8
    assert sm.qpos_adr.tolist() == [7]
    np.testing.assert_allclose(sm.torque_limit, [25.0])  # G1 elbow default


def test_missing_torque_limit_raises_when_defaults_disabled() -> None:
    spec = mujoco.MjSpec.from_string(ARM_XML.format(frc=""))
    with pytest.raises(MissingTorqueLimitError, match="left_elbow_joint"):
        build_sim_model(spec, config=SimModelConfig(use_default_torque_limits=False))


def test_unknown_joint_name_raises() -> None:
    xml = ARM_XML.format(frc="").replace("left_elbow_joint", "tail_joint")
    with pytest.raises(UnknownJointError, match="tail_joint"):
        build_sim_model(mujoco.MjSpec.from_string(xml))


def test_unknown_joints_can_be_left_passive() -> None:
    xml = ARM_XML.format(frc="").replace(
        '<geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>',
        '<geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>'
        '<body name="tip"><joint name="left_hand_thumb_0_joint"/><geom size="0.01" mass="0.1"/>'
        "</body>",
    )
    sm = build_sim_model(
        mujoco.MjSpec.from_string(xml), config=SimModelConfig(passive_unknown_joints=True)
    )
    assert sm.names == ("left_elbow_joint",) and sm.model.nu == 1 and sm.model.njnt == 2


def test_bad_timestep_rejected() -> None:
    with pytest.raises(ConfigError, match="timestep"):
        SimModelConfig(timestep=0.0)


def test_project_robot_model_builds() -> None:
    path = default_model_path()
    if not path.exists():
        pytest.skip(f"project robot model not present: {path}")
    sm = build_sim_model(path)
    assert {"left_elbow_joint", "right_finger5_joint4", "waist_pitch_joint"} <= set(sm.names)
    assert sm.model.nu == len(sm.names)


def test_gravity_model_matches_mujoco_bias_at_rest(test_sim_model) -> None:
    from robostar_sim.model import GravityModel

    rng = np.random.default_rng(0)
    sm = test_sim_model
    q = np.clip(rng.uniform(-0.5, 0.5, len(sm.names)), sm.lower, sm.upper)
    data = mujoco.MjData(sm.model)
    data.qpos[sm.qpos_adr] = q
    mujoco.mj_forward(sm.model, data)  # zero velocity: qfrc_bias is gravity only
    full = GravityModel(sm).torque(q)
    np.testing.assert_allclose(full, data.qfrc_bias[sm.dof_adr], atol=1e-9)
    # a subset: the named joints at q, every other joint at 0
    names = ["left_shoulder_roll_joint", "waist_pitch_joint"]
    idx = [sm.index(n) for n in names]
    q_sub = np.zeros(len(sm.names))
    q_sub[idx] = q[idx]
    tau = GravityModel(sm, names).torque(q[idx])
    np.testing.assert_allclose(tau, GravityModel(sm).torque(q_sub)[idx], atol=1e-9)
