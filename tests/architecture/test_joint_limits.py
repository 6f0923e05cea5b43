"""One joint-limit table (robostar_core.robot): retargeting, simulator and bridge read it."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robostar_core.robot import (
    EMBEDDED_MJCF,
    EMBEDDED_SCENE,
    UnknownJointError,
    joint_limit,
    limit_vector,
)


def _hinge_names(path) -> list[str]:
    m = mujoco.MjModel.from_xml_path(str(path))
    return [
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(m.njnt)
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    ]


def test_every_joint_of_the_embedded_robot_has_a_sane_row() -> None:
    names = _hinge_names(EMBEDDED_MJCF)
    assert len(names) == 57  # 17 body (waist + arms) + 2 x 20 hand joints
    for n in names:
        row = joint_limit(n)
        assert 0 < row.command_velocity <= row.velocity, n
        assert row.torque > 0, n


def test_rows_by_name_and_unknown_names() -> None:
    assert joint_limit("left_elbow_joint") == joint_limit("right_elbow_joint")
    assert joint_limit("left_finger1_joint2").velocity == 11.1  # thumb (vendor URDF)
    assert joint_limit("left_finger3_joint2").velocity == 8.115
    assert joint_limit("waist_yaw_joint").velocity == 32.0
    with pytest.raises(UnknownJointError, match="unknown joint 'tail_joint'"):
        joint_limit("tail_joint")
    with pytest.raises(ValueError, match="unknown column"):
        limit_vector(["waist_yaw_joint"], "acceleration")


def test_retargeting_simulator_and_bridge_read_the_same_table() -> None:
    from robostar_retarget.robot import load_robot
    from robostar_sim.bridge import G1Bridge
    from robostar_sim.model import build_sim_model
    from robostar_sim.sim import G1Sim

    _, spec = load_robot()
    hands = np.array(["finger" in n for n in spec.joint_names])
    np.testing.assert_array_equal(
        spec.velocity_limits[~hands], limit_vector(spec.joint_names, "velocity")[~hands]
    )  # the arm QP's velocity limits: the vendor maximum
    np.testing.assert_array_equal(
        spec.velocity_limits[hands], limit_vector(spec.joint_names, "command_velocity")[hands]
    )  # the hands': what the simulator and the bridge pass, with headroom under the vendor's
    assert np.all(spec.velocity_limits[hands] < limit_vector(spec.joint_names, "velocity")[hands])
    sm = build_sim_model(EMBEDDED_SCENE)
    sim = G1Sim(sm)
    np.testing.assert_array_equal(
        sim.follower.max_velocity, limit_vector(sm.names, "command_velocity")
    )
    bridge = G1Bridge(sm.names, sm.lower, sm.upper, sm.torque_limit)
    np.testing.assert_array_equal(
        bridge.follower.max_velocity, limit_vector(sm.names, "command_velocity")
    )
    # torque: a model's own actuatorfrcrange wins; without one, both fall back to the table
    xml = """<mujoco><worldbody><body><joint name="left_elbow_joint" axis="0 1 0"
      range="-1 1"/><geom size="0.05" mass="1"/></body></worldbody></mujoco>"""
    bare = build_sim_model(mujoco.MjSpec.from_string(xml))
    assert bare.torque_limit.tolist() == [joint_limit("left_elbow_joint").torque]
    model = mujoco.MjModel.from_xml_path(str(EMBEDDED_MJCF))
    for i, n in enumerate(spec.joint_names):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
        want = model.jnt_actfrcrange[j, 1] if model.jnt_actfrclimited[j] else joint_limit(n).torque
        assert spec.torque_limits[i] == pytest.approx(want), n
