"""Arm QP: tracking reachable targets, collision avoidance, limits, QP failure fallback."""

from __future__ import annotations

import mink
import mujoco
import numpy as np
import pytest

from robostar_retarget import ConfigError, UnknownSolverError, load_robot
from robostar_retarget.arm import ArmIK, ArmIKConfig

DT = 1.0 / 24.0


@pytest.fixture(scope="module")
def spec():
    return load_robot()[1]


@pytest.fixture(scope="module")
def ik(spec):
    return ArmIK(spec)


def _min_pair_distance(ik: ArmIK, pairs, q: np.ndarray) -> float:
    data = mujoco.MjData(ik.model)
    data.qpos[ik.qpos_adr] = q
    mujoco.mj_kinematics(ik.model, data)
    mujoco.mj_collision(ik.model, data)  # not needed for geomDistance, keeps data consistent
    best = np.inf
    fromto = np.zeros(6)
    for group_a, group_b in pairs:
        for a in group_a:
            for b in group_b:
                best = min(best, mujoco.mj_geomDistance(ik.model, data, a, b, 1.0, fromto))
    return best


@pytest.mark.parametrize("seed", [0, 1])
def test_reachable_target_is_tracked_to_millimetres(ik, seed):
    rng = np.random.default_rng(seed)
    q_true = ik.clamp(ik.nominal + rng.uniform(-0.35, 0.35, ik.nominal.size))
    q_true[:3] = 0.0  # waist at zero: the targets' task space
    goal = ik.frames(q_true[None])
    ik.reset()
    for _ in range(30):  # streaming the same target: converges over frames
        sol = ik.solve(goal["elbow"][0], goal["wrist"][0], goal["wrist_rotation"][0], DT)
        assert not sol.failed
    got = ik.frames(sol.q[None])
    assert np.linalg.norm(got["wrist"] - goal["wrist"], axis=-1).max() < 2e-3
    assert np.linalg.norm(got["elbow"] - goal["elbow"], axis=-1).max() < 5e-3


def test_collision_avoidance_keeps_crossing_hands_apart(spec, ik):
    free = ArmIK(spec, ArmIKConfig(collision_avoidance=False))
    # both wrists sweep across the midline toward each other's side at the same height
    T = 36
    s = np.linspace(0.0, 1.0, T)
    y = 0.22 - 0.44 * s  # left wrist goes from +0.22 to -0.22 (right wrist mirrored)
    elbow = np.stack([np.c_[0.05 + 0 * s, 0.18 + 0 * s, 0.9 + 0 * s],
                      np.c_[0.05 + 0 * s, -0.18 + 0 * s, 0.9 + 0 * s]], axis=1)  # fmt: skip
    wrist = np.stack(
        [np.c_[0.28 + 0 * s, y, 0.95 + 0 * s], np.c_[0.28 + 0 * s, -y, 0.95 + 0 * s]], 1
    )
    R = ik.frames(ik.nominal[None])["wrist_rotation"][0]
    dist = {}
    for name, solver in (("avoid", ik), ("free", free)):
        solver.reset()
        worst = np.inf
        for t in range(T):
            q = solver.solve(elbow[t], wrist[t], R, DT).q
            worst = min(worst, _min_pair_distance(ik, ik.collision_pairs[:1], q))
        dist[name] = worst
    assert dist["free"] < -0.01  # without the limit the hands interpenetrate ...
    assert dist["avoid"] > -2e-3  # ... with it they stay apart (margin 1 cm, QP linearised)


def test_a_pair_that_starts_inside_each_other_is_pushed_apart(spec):
    """A hand envelope that grows into the other hand between frames (a thumb opening) is
    separated over the next frames; plain mink only stops it from going deeper."""
    ik = ArmIK(spec)
    ik.reset()
    goal = ik.frames(ik.nominal[None])
    hold = (goal["elbow"][0], goal["wrist"][0], goal["wrist_rotation"][0])
    for _ in range(5):
        q = ik.solve(*hold, DT).q
    pairs = [([ik._envelopes[("left", "thumb")]], [ik._envelopes[("right", "thumb")]])]
    data = mujoco.MjData(ik.model)
    data.qpos[ik.qpos_adr] = q
    mujoco.mj_kinematics(ik.model, data)
    # grow the left thumb box until it reaches 2 cm into the right one (in world: along the
    # line between them), expressed in the left palm frame
    gl, gr = pairs[0][0][0], pairs[0][1][0]
    palm = ik.model.geom_bodyid[gl]
    R, p = data.xmat[palm].reshape(3, 3), data.xpos[palm]
    target = R.T @ (data.geom_xpos[gr] - p)
    ik.set_hand_envelope("left", np.array([[0.0, 0.0, 0.04]]), target[None], 0.01)
    start = _min_pair_distance(ik, pairs, q)
    assert start < -0.01
    for _ in range(8):
        q = ik.solve(*hold, DT).q
    assert _min_pair_distance(ik, pairs, q) > start + 0.02


def test_solution_stays_within_limits_for_far_targets(ik):
    ik.reset()
    far = np.array([[1.5, 2.0, 3.0], [-2.0, -1.5, -1.0]])
    R = np.stack([np.eye(3), np.eye(3)])
    for _ in range(10):
        sol = ik.solve(far, far, R, DT)
        assert np.all(sol.q >= ik.lower) and np.all(sol.q <= ik.upper)
        assert np.isfinite(sol.q).all()


def test_qp_failure_keeps_the_previous_solution(ik, monkeypatch):
    ik.reset()
    goal = ik.frames(ik.nominal[None])
    q_before = ik.q.copy()

    def broken(*args, **kwargs):
        raise mink.NoSolutionFound("daqp")

    monkeypatch.setattr(mink, "solve_ik", broken)
    sol = ik.solve(goal["elbow"][0] + 0.05, goal["wrist"][0], goal["wrist_rotation"][0], DT)
    assert sol.failed and "daqp" in sol.message
    np.testing.assert_array_equal(sol.q, q_before)


def test_solver_is_selectable_and_unknown_solver_is_named(spec):
    ArmIK(spec, ArmIKConfig(solver="osqp", collision_avoidance=False))
    with pytest.raises(UnknownSolverError, match="no_such_solver"):
        ArmIK(spec, ArmIKConfig(solver="no_such_solver"))


@pytest.mark.parametrize(
    ("field", "value"),
    [("wrist_position_cost", -1.0), ("posture_cost", np.nan), ("max_iterations", 0)],
)
def test_bad_config_raises(field, value):
    with pytest.raises(ConfigError, match=field):
        ArmIKConfig(**{field: value})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_collision_rows_equal_minks_own_limit(spec, seed):
    """The vectorised collision rows are mink's CollisionAvoidanceLimit at dt = 1 (row for
    row, same order) with the separation demand on pairs closer than d_min, on random arm
    poses that bring hands and torso within the detection distance."""
    from robostar_retarget.arm import DisplacementCollisionLimit

    ik = ArmIK(spec)
    limit = next(lim for lim in ik.limits if isinstance(lim, DisplacementCollisionLimit))
    inner = limit.inner
    rng = np.random.default_rng(seed)
    checked_close = 0
    for _ in range(40):
        q = rng.uniform(ik.lower, ik.upper)
        ik.configuration.update(ik._qpos(q))
        got = limit.compute_qp_inequalities(ik.configuration, DT)
        ref = inner.compute_qp_inequalities(ik.configuration, 1.0)
        active = np.isfinite(ref.h)
        if not active.any():
            assert got.inactive
            continue
        h = ref.h[active].copy()
        close = h <= inner.bound_relaxation
        d = np.array(
            [
                mujoco.mj_geomDistance(ik.model, ik.configuration.data, *inner.geom_id_pairs[i],
                                       inner.collision_detection_distance, np.zeros(6))
                for i in np.flatnonzero(active)
            ]
        )  # fmt: skip
        demand = inner.gain * (d - inner.minimum_distance_from_collisions)
        h[close] = np.maximum(demand, -limit.max_separation)[close] + inner.bound_relaxation
        checked_close += int(close.sum())
        np.testing.assert_allclose(got.G, ref.G[active], atol=1e-9)
        np.testing.assert_allclose(got.h, h, atol=1e-12)
    assert checked_close > 0  # the poses did exercise the separation demand
