"""The two hands in the arm QP: capsule geometry against MuJoCo's, the rows' Jacobian, and the
streamed output kept apart at the frames and between them."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from robostar_data.synth import SynthSign
from robostar_retarget import Retargeter
from robostar_retarget.retargeter import RetargetConfig
from robostar_retarget.two_hand import TwoHandLimit

DT = 1.0 / 24.0

# "Is the chef easy today?": the hands meet (the boxes-only QP left them 11.8 mm inside)
SENTENCE = ("val", 19)


@pytest.fixture(scope="module")
def rt() -> Retargeter:
    return Retargeter()


@pytest.fixture(scope="module")
def streamed(rt):
    split, idx = SENTENCE
    m = SynthSign(seed=0).split(split)[idx]
    rt.reset()
    out = np.stack([r.positions for r in rt.retarget_frames(m.data, fps=m.fps)])
    return m, out


def _collision_geoms(model: mujoco.MjModel, root: str, *, below: str | None = None) -> list[int]:
    """Collision geoms of the subtree of body ``root`` (without the subtree of ``below``)."""
    top = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root)
    cut = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, below) if below else -2
    out = []
    for g in range(model.ngeom):
        chain, b = set(), int(model.geom_bodyid[g])
        while b > 0:
            chain.add(b)
            b = int(model.body_parentid[b])
        if (
            top in chain
            and cut not in chain
            and (model.geom_contype[g] or model.geom_conaffinity[g])
        ):
            out.append(g)
    return out


class _Clearance:
    """MuJoCo's smallest distance, in the full model, between one hand's phalanges and the other
    hand (phalanges, palm) and arm (its capsules below the shoulder): what TwoHandLimit checks."""

    def __init__(self, rt: Retargeter) -> None:
        self.model, self.spec = rt.model, rt.spec
        self.data = mujoco.MjData(self.model)
        self.adr = np.array(
            [self.model.joint(n).qposadr[0] for n in self.spec.joint_names], dtype=int
        )
        m = self.model
        parts = {}
        for side in ("left", "right"):
            hand = _collision_geoms(m, f"{side}_palm_link")
            fingers = [g for g in hand if "finger" in m.body(m.geom_bodyid[g]).name]
            arm = _collision_geoms(m, f"{side}_shoulder_yaw_link", below=f"{side}_palm_link")
            links = [g for g in arm if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
            parts[side] = (fingers, [g for g in hand if g not in fingers] + links)
        (fl, ol), (fr, orr) = parts["left"], parts["right"]
        self.pairs = [(a, b) for a in fl for b in fr + orr] + [(a, b) for a in ol for b in fr]

    def __call__(self, q: np.ndarray) -> float:
        self.data.qpos[:] = self.model.qpos0
        self.data.qpos[self.adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        ft = np.zeros(6)
        return min(
            mujoco.mj_geomDistance(self.model, self.data, a, b, 0.2, ft) for a, b in self.pairs
        )


def _limit_at(rt: Retargeter, q: np.ndarray) -> tuple[TwoHandLimit, mujoco.MjData]:
    """The arm QP's two-hand limit given the hands of the full pose ``q`` and its data at it."""
    lim = rt.arm.two_hand
    seg = rt._hand_segments(q[None])
    for side in ("left", "right"):
        radii = rt.hands[side].hand.collision.radii
        lim.set_hand(
            side, seg[side][0].reshape(-1, 2, 3), radii.reshape(-1), np.repeat(range(5), 4)
        )
    data = mujoco.MjData(rt.arm.model)
    data.qpos[rt.arm.qpos_adr] = q[rt.arm.spec_index]
    mujoco.mj_kinematics(rt.arm.model, data)
    mujoco.mj_comPos(rt.arm.model, data)
    return lim, data


def test_clearance_is_mujocos_between_the_hand_geoms(rt, streamed):
    """On the frames where the hands are within 3 cm, the limit's closest pair is MuJoCo's
    (capsule-capsule exact; capsule-palm checked at 3 points along a phalanx), the other
    arm's capsules included."""
    _, out = streamed
    mj = _Clearance(rt)
    diffs = []
    for q in out:
        ref = mj(q)
        if ref > 0.03:
            continue
        lim, data = _limit_at(rt, q)
        diffs.append(float(lim.closest(data)[0].min()) - ref)
    diffs = np.abs(diffs)
    assert len(diffs) >= 20
    assert np.median(diffs) < 1e-4 and diffs.max() < 2e-3


def test_hands_clearance_is_mujocos_and_leaves_the_qp_alone(rt, streamed):
    """Retargeter.hands_clearance (what the tempo warp checks its steps with) is MuJoCo's
    distance between the hands where they are within 3 cm, inf where nothing is within the
    detection distance, and does not touch the arm QP's own limit."""
    _, out = streamed
    mj = _Clearance(rt)
    ref = np.array([mj(q) for q in out])
    got = rt.hands_clearance(out)
    near = ref < 0.03
    assert near.sum() >= 20
    assert np.abs(got[near] - ref[near]).max() < 2e-3
    far = ~np.isfinite(got)
    assert np.all(ref[far] > rt.arm.two_hand.detection_distance - 2e-3)
    lim = rt.arm.two_hand
    before = {s: [a.copy() for a in lim._hands[s]] for s in lim._hands}
    rt.hands_clearance(out[:3])
    for side, arrays in before.items():
        for a, b in zip(arrays, lim._hands[side], strict=True):
            np.testing.assert_array_equal(a, b)


def test_rows_predict_the_clearance_change(rt, streamed):
    """Each row's G is minus the clearance's derivative: a small random step changes every
    near pair's clearance by -G dq to first order."""
    _, out = streamed
    mj = _Clearance(rt)
    q = min(out, key=mj)  # the closest frame
    lim, data = _limit_at(rt, q)
    model = rt.arm.model
    conf = type("C", (), {"model": model, "data": data})()
    lim.set_start(None)  # rows at the frame only
    rows = lim._rows(model, data, 1.0)
    d0 = lim.closest(data)[0].copy()
    near = d0 < lim.detection_distance
    rng = np.random.default_rng(0)
    for _ in range(3):
        dq = rng.normal(0.0, 1e-4, model.nv)
        moved = mujoco.MjData(model)
        moved.qpos[:] = data.qpos
        mujoco.mj_integratePos(model, moved.qpos, dq, 1.0)
        mujoco.mj_kinematics(model, moved)
        d1 = lim.closest(moved)[0][near]
        np.testing.assert_allclose(d1 - d0[near], -rows[0] @ dq, atol=3e-6)
    assert lim.compute_qp_inequalities(conf, 1.0).G.shape == rows[0].shape


def test_streamed_hands_stay_apart_at_and_between_frames(rt, streamed):
    """The QP keeps the hands' real geometry apart (the margin less a few mm of linearisation)
    and the straight path between consecutive frames clear, where the boxes-only QP left the
    hands inside each other."""
    _, out = streamed
    mj = _Clearance(rt)
    margin = rt.config.arm.two_hand_minimum_distance
    at_frames = np.array([mj(q) for q in out])
    assert at_frames.min() > margin - 0.006
    near = np.flatnonzero(np.minimum(at_frames[:-1], at_frames[1:]) < 0.06)
    assert len(near) > 10  # the sentence does bring the hands together
    between = [mj(0.5 * (out[t] + out[t + 1])) for t in near]
    assert min(between) > 0.0

    boxes = Retargeter(
        config=replace(
            RetargetConfig(), arm=replace(RetargetConfig().arm, two_hand_phalanges=False)
        )
    )
    m, _ = streamed
    boxed = np.stack([r.positions for r in boxes.retarget_frames(m.data, fps=m.fps)])
    assert min(mj(q) for q in boxed) < 0.0  # what this replaced


def test_the_qp_sees_the_fingers_that_are_sent(rt, streamed):
    """The streamed step decides the output fingers before the arm QP: the capsules the QP
    checked are those of the hand joints sent (and of the frame before)."""
    m, _ = streamed
    rt.reset()
    prev = None
    for frame in m.data[40:52]:
        sent = rt.retarget_frame(frame, fps=m.fps).positions
        seg = rt._hand_segments(np.stack([sent] + ([prev] if prev is not None else [])))
        for side in ("left", "right"):
            capsules, *_, link = rt.arm.two_hand._hands[side]
            got = capsules[~link].reshape(-1, 5, 4, 2, 3)
            np.testing.assert_allclose(got[0], seg[side][0], atol=1e-12)
            if prev is not None:
                np.testing.assert_allclose(got[1], seg[side][1], atol=1e-12)
        prev = sent


def test_bad_hand_input_is_refused(rt):
    lim = TwoHandLimit(rt.arm.model)
    seg = np.zeros((4, 2, 3))
    with pytest.raises(ValueError, match="segments"):
        lim.set_hand("left", seg, np.ones(3), np.zeros(4, int))
    with pytest.raises(ValueError, match="segments"):
        lim.set_hand("left", np.full((4, 2, 3), np.nan), np.ones(4), np.zeros(4, int))
    with pytest.raises(ValueError, match="parts"):
        lim.set_hand("left", seg, np.ones(4), np.full(4, 99))
    assert not lim.active  # nothing was taken


def _give_hands(rt: Retargeter, q: np.ndarray) -> None:
    """The arm QP's two-hand rows get the hands of ``q`` (as the retargeter gives them)."""
    seg = rt._hand_segments(q[None])
    for side in ("left", "right"):
        radii = rt.hands[side].hand.collision.radii
        rt.arm.set_hand_segments(
            side, seg[side][0].reshape(-1, 2, 3), radii.reshape(-1), np.repeat(range(5), 4)
        )


@pytest.mark.parametrize("gain", [0.5, 1.0])
def test_hands_slow_down_as_they_near_each_other(gain):
    """Wrist targets that cross at 2 m/s (a generated sign in the soak closed 17 cm in two
    frames): the hands stop at the margin, and with an approach gain no frame closes more than
    that share of the gap above it (1.0: one frame may close most of it)."""
    cfg = RetargetConfig()
    rt = Retargeter(config=replace(cfg, arm=replace(cfg.arm, two_hand_approach_gain=gain)))
    ik = rt.arm
    q = rt.neutral.copy()
    _give_hands(rt, q)
    lim, margin = ik.two_hand, ik.config.two_hand_minimum_distance
    fr = ik.frames(ik.nominal[None])
    elbow, R = fr["elbow"][0], fr["wrist_rotation"][0]
    apart = np.array([[0.30, 0.18, 0.95], [0.30, -0.18, 0.95]])
    crossed = np.array([[0.30, -0.02, 0.95], [0.30, 0.02, 0.95]])
    ik.reset()
    for _ in range(5):  # settle apart
        ik.solve(elbow, apart, R, DT)
    gaps = []
    for t in range(16):  # each wrist target at 1 m/s toward the other side (2 m/s closing)
        target = apart + min(1.0, (t + 1) * DT / 0.2) * (crossed - apart)
        sol = ik.solve(elbow, target, R, DT)
        assert not sol.failed
        data = mujoco.MjData(ik.model)
        data.qpos[ik.qpos_adr] = sol.q
        mujoco.mj_kinematics(ik.model, data)
        gaps.append(float(lim.closest(data)[0].min()) - margin)
    gaps = np.array(gaps)
    assert gaps.min() > -0.004  # stopped at the margin (a few mm of linearisation)
    # share of each frame's starting gap that the frame closed (while the gap was > 1 cm)
    closed = (gaps[:-1] - gaps[1:]) / gaps[:-1]
    closed = closed[gaps[:-1] > 0.01]
    if gain < 1.0:
        assert closed.max() <= gain + 0.05
    else:
        assert closed.max() > 0.7  # without the bound a frame closes most of the gap
