"""Hand self-collision: distances against MuJoCo's own collision, gradients, and the retargeter
output kept apart (the fingers of one hand must not pass through each other or the palm)."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from robostar_retarget import Retargeter
from robostar_retarget.hand_collision import box_distance, closest_parameters, segments


@pytest.fixture(scope="module")
def rt():
    return Retargeter()


def _set_hand(model, data, names, q):
    data.qpos[:] = 0.0
    for name, v in zip(names, q, strict=True):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        data.qpos[model.jnt_qposadr[j]] = v
    mujoco.mj_forward(model, data)


def _mujoco_same_hand_distances(model, data, side):
    """{(body a, body b): distance [m]} of MuJoCo's contacts within one hand (margin widened)."""
    out = {}
    for c in data.contact[: data.ncon]:
        a = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[c.geom1])
        b = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[c.geom2])
        if a.startswith(side) and b.startswith(side) and "finger" in a + b:
            out[tuple(sorted((a, b)))] = min(out.get(tuple(sorted((a, b))), np.inf), c.dist)
    return out


def test_closest_parameters_match_a_dense_search():
    rng = np.random.default_rng(0)
    a0, a1, b0, b1 = rng.normal(size=(4, 200, 3))
    s, t = closest_parameters(a0, a1, b0, b1)
    d = np.linalg.norm(a0 + s[:, None] * (a1 - a0) - b0 - t[:, None] * (b1 - b0), axis=-1)
    grid = np.linspace(0, 1, 201)
    pa = a0[:, None] + grid[None, :, None] * (a1 - a0)[:, None]  # (200, 201, 3)
    pb = b0[:, None] + grid[None, :, None] * (b1 - b0)[:, None]
    brute = np.linalg.norm(pa[:, :, None] - pb[:, None, :], axis=-1).min(axis=(1, 2))
    assert np.all(d <= brute + 1e-9)
    assert np.all(brute - d < 0.02)  # the grid's resolution


def test_box_distance_inside_outside_and_normals():
    half = np.array([0.01, 0.02, 0.03])
    p = np.array([[0.0, 0.0, 0.05], [0.0, 0.019, 0.0], [0.02, 0.0, 0.0]])
    d, n = box_distance(p, half)
    np.testing.assert_allclose(d, [0.02, -0.001, 0.01], atol=1e-12)
    np.testing.assert_allclose(n, [[0, 0, 1], [0, 1, 0], [1, 0, 0]], atol=1e-12)


def test_clearances_agree_with_mujoco_collision(rt):
    """Our capsule and box distances are MuJoCo's contact distances for the same bodies."""
    model, side = rt.model, "right"
    hm = rt.hands[side].hand
    col = hm.collision
    m = copy.deepcopy(model)
    m.geom_margin[:] = 0.01  # report pairs up to 1 cm apart
    data = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    bname = lambda f, i: f"{side}_finger{f + 1}_link{i + 1}"  # noqa: E731
    checked = 0
    for _ in range(40):
        q = rng.uniform(hm.lower, hm.upper)
        _set_hand(m, data, hm.joint_names, q)
        ref = _mujoco_same_hand_distances(m, data, side)
        pair_c, palm_c = col.clearances(segments(hm.forward(q[None])))
        for (f, i, g, j), c in zip(col.pairs, pair_c[0], strict=True):
            key = tuple(sorted((bname(f, i), bname(g, j))))
            if key in ref and c < 0.009:
                # a body pair has one capsule each: the same distance
                assert abs(ref[key] - c) < 1e-6, (key, ref[key], c)
                checked += 1
        palm = f"{side}_palm_link"
        for (f, i), c in zip(col.palm_points, palm_c[0], strict=True):
            key = tuple(sorted((bname(f, i), palm)))
            if key in ref:
                # sampled points can only be farther than the capsule's true distance
                assert c >= ref[key] - 1e-6
    assert checked > 30


def test_clearance_jacobian_matches_finite_differences(rt):
    hr = rt.hands["right"]
    hm, col = hr.hand, hr.hand.collision
    q = np.random.default_rng(2).uniform(hm.lower, hm.upper)
    fk = hm.forward(q[None])
    pair_c, palm_c, pair_geo, palm_geo = col.evaluate(segments(fk))
    dc = hr._clearance_jacobian(fk, pair_geo, palm_geo)[0]
    base = np.concatenate([pair_c, palm_c], axis=1)[0]
    eps = 1e-7
    for k in range(20):
        dq = q.copy()
        dq[k] += eps
        a, b = col.clearances(segments(hm.forward(dq[None])))
        num = (np.concatenate([a, b], axis=1)[0] - base) / eps
        np.testing.assert_allclose(dc[:, k], num, atol=1e-5)


def test_separate_moves_colliding_poses_only_and_within_bounds(rt):
    hr = rt.hands["right"]
    hm, col = hr.hand, hr.hand.collision
    rng = np.random.default_rng(4)
    q = rng.uniform(hm.lower, hm.upper, (64, 20))
    before = np.minimum(*(c.min(axis=1) for c in col.clearances(segments(hm.forward(q)))))
    clear = before > hr.config.collision_margin
    assert clear.any() and (~clear).any()
    out = hr.separate(q)
    np.testing.assert_array_equal(out[clear], q[clear])
    after = np.minimum(*(c.min(axis=1) for c in col.clearances(segments(hm.forward(out)))))
    assert np.median(after[~clear]) > -5e-4 and after.min() > before.min()
    # run to convergence: every pose ends within 0.15 mm of the margin (1.27 mm when the
    # separation stopped at the solver's frame tolerance)
    assert after[~clear].min() > hr.config.collision_margin - 1.5e-4
    step = 0.05
    boxed = hr.separate(q, lower=q - step, upper=q + step)
    assert np.all(np.abs(boxed - q) <= step + 1e-12)
    assert np.all((boxed >= hm.lower) & (boxed <= hm.upper))


@pytest.mark.parametrize("mode", ["batch", "stream"])
def test_retargeted_hands_do_not_interpenetrate(rt, mode):
    """MuJoCo's collision (not ours) on SynthSign test sentences: without the hinges 56-63 %
    of frames have fingers of one hand inside each other (up to 16 mm)."""
    from robostar_data.synth.corpus import SynthSign

    motions = SynthSign(seed=0).split("test")[:4]
    model = rt.model
    data = mujoco.MjData(model)
    depths = []
    for m in motions:
        if mode == "batch":
            P = rt.retarget(m).positions
        else:
            rt.reset()
            P = np.stack([rt.retarget_frame(f, fps=m.fps).positions for f in m.data])
        for q in P:
            _set_hand(model, data, rt.spec.joint_names, q)
            d = [
                v
                for s in ("left", "right")
                for v in _mujoco_same_hand_distances(model, data, s).values()
            ]
            depths.append(min(d, default=0.0))
    depths = np.array(depths)
    assert (depths < -1e-3).mean() < 0.02
    # the output stage's separation runs to convergence (it stopped early, leaving up to
    # 5.7 mm (batch) and 4.2 mm (stream) on these sentences)
    assert depths.min() > -0.003


def test_arm_qp_hand_envelopes_follow_the_hand_pose(rt):
    """The arm QP's proxies of each hand are refitted to the frame's fingers and thumb: every
    phalanx capsule lies inside them, and a folded thumb moves its proxy out of the palm."""
    side = "right"
    hm = rt.hands[side].hand
    arm = rt.arm
    radius = float(hm.collision.radii.max())
    rng = np.random.default_rng(6)
    centres = []
    for _ in range(5):
        q_h = rng.uniform(hm.lower, hm.upper)
        q = rt.neutral.copy()
        q[rt.hand_index[side]] = q_h
        rt._fit_envelopes(q)
        seg = segments(hm.forward(q_h[None]))[0]
        for part, pts in (("fingers", seg[1:, 1:]), ("thumb", seg[0, 1:])):
            g = arm._envelopes[(side, part)]
            lo = arm.model.geom_pos[g] - arm.model.geom_size[g]
            hi = arm.model.geom_pos[g] + arm.model.geom_size[g]
            pts = pts.reshape(-1, 3)
            assert np.all(pts - radius >= lo - 1e-9) and np.all(pts + radius <= hi + 1e-9)
        centres.append(arm.model.geom_pos[arm._envelopes[(side, "thumb")]].copy())
    assert np.ptp(np.array(centres), axis=0).max() > 0.01  # the thumb proxy moved
    g = arm._envelopes[(side, "thumb")]
    assert arm.model.geom_rbound[g] >= np.linalg.norm(arm.model.geom_size[g])
    rt.reset()
