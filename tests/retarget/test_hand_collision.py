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


def test_compiled_clearance_is_the_numpy_one(rt):
    """``HandRetargeter.clearance`` (numba kernel when installed) against the numpy
    clearances of every pair and palm point, reduced here."""
    hr = rt.hands["right"]
    q = np.random.default_rng(3).uniform(hr.hand.lower, hr.hand.upper, (500, 20))
    pair_c, palm_c = hr.hand.collision.clearances(segments(hr.hand.forward(q)))
    expected = np.minimum(pair_c.min(axis=1), palm_c.min(axis=1))
    assert (expected < 0).any() and (expected > 0).any()
    np.testing.assert_allclose(hr.clearance(q), expected, rtol=0, atol=1e-12)


def test_path_clearance_is_its_worst_interior_sample(rt):
    hr = rt.hands["right"]
    rng = np.random.default_rng(7)
    a, b = rng.uniform(hr.hand.lower, hr.hand.upper, (2, 16, 20))
    np.testing.assert_allclose(hr.path_clearance(a, a), hr.clearance(a))
    for S in (1, 3, 6):
        inner = [hr.clearance(a + k / (S + 1) * (b - a)) for k in range(1, S + 1)]
        np.testing.assert_allclose(hr.path_clearance(a, b, samples=S), np.min(inner, axis=0))


def _cut_through_pairs(hr, n=4000, seed=11):
    """Clear pose pairs half a random step apart, and which of their straight paths cut
    through the hand."""
    margin = hr.config.collision_margin
    rng = np.random.default_rng(seed)
    q = rng.uniform(hr.hand.lower, hr.hand.upper, (n, 20))
    q = q[hr.clearance(q) > margin]
    m = len(q) // 2
    prev, nxt = q[:m], q[:m] + 0.5 * (q[m : 2 * m] - q[:m])
    keep = hr.clearance(nxt) > margin
    prev, nxt = prev[keep], nxt[keep]
    return prev, nxt, hr.path_clearance(prev, nxt) < -hr.config.sweep_depth


def test_plan_step_goes_around_and_arrives(rt):
    """Two clear poses whose straight path cuts through the hand (deeper than
    ``sweep_depth``): each planned step is clear (checked at four times the samples of the
    check), stays in the caller's box, and the hand reaches the target within a few frames;
    clear paths are left alone."""
    hr = rt.hands["right"]
    prev, nxt, through = _cut_through_pairs(hr)
    assert through.sum() >= 10 and (~through).any()
    for k in np.flatnonzero(~through)[:10]:
        np.testing.assert_array_equal(hr.plan_step(prev[k], nxt[k]), nxt[k])
    box = 0.3  # [rad] per frame
    depth = hr.config.sweep_depth
    arrived = 0
    for k in np.flatnonzero(through):
        cur = prev[k]
        for _ in range(12):
            # as the output stage: the step velocity-limited and separated, then planned
            lo, hi = cur - box, cur + box
            goal = hr.separate(np.clip(nxt[k], lo, hi)[None], lower=lo, upper=hi)[0]
            out = hr.plan_step(cur, goal, lower=lo, upper=hi)
            if np.array_equal(out, goal) and hr.path_clearance(cur, out)[0] < -depth:
                break  # no route: the step as planned (counted as not arrived)
            assert np.all(np.abs(out - cur) <= box + 1e-9)
            assert hr.path_clearance(cur, out, samples=12)[0] > -depth - 1e-3
            cur = out
            if np.abs(cur - nxt[k]).max() < 1e-3:
                arrived += 1
                break
    assert arrived >= 0.8 * through.sum(), (arrived, int(through.sum()))


def test_streamed_hands_do_not_cut_through_themselves_between_frames(rt):
    """Validation sentence 13 of SynthSign: in one frame the right thumb crosses the middle
    fingertip while the fingers curl; both frames are clear, the straight path between them
    went 15 mm through (the simulated thumb jammed there)."""
    from robostar_data.synth.corpus import SynthSign

    m = SynthSign(seed=0).split("val")[13]
    rt.reset()
    P = np.stack([r.positions for r in rt.retarget_frames(m.data, fps=m.fps)])
    for side, hr in rt.hands.items():
        q = P[:, rt.hand_index[side]]
        assert hr.path_clearance(q[:-1], q[1:]).min() > -1e-3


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


def _assert_in_envelopes(arm, side, seg, radius):
    """Every phalanx capsule of one hand's (5, 4, 2, 3) segments lies in the arm QP's proxies
    of that hand (fingers 2-5 box, thumb box)."""
    for part, pts in (("fingers", seg[1:, 1:]), ("thumb", seg[0, 1:])):
        g = arm._envelopes[(side, part)]
        lo = arm.model.geom_pos[g] - arm.model.geom_size[g]
        hi = arm.model.geom_pos[g] + arm.model.geom_size[g]
        pts = pts.reshape(-1, 3)
        assert np.all(pts - radius >= lo - 1e-9) and np.all(pts + radius <= hi + 1e-9)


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
        _assert_in_envelopes(arm, side, segments(hm.forward(q_h[None]))[0], radius)
        centres.append(arm.model.geom_pos[arm._envelopes[(side, "thumb")]].copy())
    assert np.ptp(np.array(centres), axis=0).max() > 0.01  # the thumb proxy moved
    g = arm._envelopes[(side, "thumb")]
    assert arm.model.geom_rbound[g] >= np.linalg.norm(arm.model.geom_size[g])
    rt.reset()


def test_streamed_hand_envelopes_cover_the_motion_into_the_frame(rt):
    """While streaming, the arm QP's proxies of a hand hold its fingers of the last output
    frame as well as those of the frame being solved: the fingers move on the way between the
    two (and may be taken around, not straight), and the other arm must keep clear of all of
    it."""
    from robostar_data.synth.corpus import SynthSign

    m = SynthSign(seed=0).split("val")[13]
    rt.reset()
    arm = rt.arm
    for t in range(40):
        before = rt._q.copy()
        rt.retarget_frame(m.data[t], fps=m.fps)
        for side, hr in rt.hands.items():
            radius = float(hr.hand.collision.radii.max())
            seg = segments(hr.hand.forward(before[rt.hand_index[side]][None]))[0]
            _assert_in_envelopes(arm, side, seg, radius)
    rt.reset()
