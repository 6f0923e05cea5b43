"""Rendering glosses as 133-D motion: sign segments, transitions, holds, signer variation.

A rendering is a timeline of per-hand states (wrist target [m], forearm twist and wrist
flexion [rad], flat-relative 45-D handshape) plus head/face channels, built from

* a rest pose (hands lowered in front of the thighs) at the start and the end,
* one segment per gloss: a hold-in, the sign's movement, a hold-out
  (:func:`sign_segment`), or a fingerspelled word (:func:`fingerspell_segment`),
* minimum-jerk transitions between consecutive segments, whose length grows with the
  distance the wrists travel (co-articulation),

then turned into joint angles by the analytic arm IK (:func:`motion.arm_ik.solve_arm`).
A :class:`Signer` holds the per-rendering variation (tempo, amplitude, posture, location
and handshape offsets, elbow swivel), so two renderings of the same glosses differ.
Wrist targets are kept at least :data:`MIN_FORWARD` [m] in front of the torso/face.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from robostar_core.motion import layout
from robostar_core.motion.arm_ik import DEFAULT_ELBOW_HINT, solve_arm
from robostar_core.motion.fingerspelling import FINGERSPELL_FLEXION, FINGERSPELL_TWIST
from robostar_core.motion.hand import (
    BUILTIN_HAND_MEAN,
    FINGER_JOINTS,
    MIRROR,
    hand_pose,
    mirror_hand,
)
from robostar_data.synth import phonology as ph

_XM = np.array([-1.0, 1.0, 1.0])  # mirror a position across the midline
MIN_FORWARD = 0.15  # [m] smallest wrist z in front of the body at torso/face height
# forearm pronation and wrist extension [rad] that put the fingerspelling palm forward and the
# fingers up at FINGERSPELL_LOCATION (found by a grid search): one definition, in the core
TWIST_LIMIT = 1.7  # [rad] forearm pronation/supination range from the thumb-up neutral
FLEXION_LIMIT = 0.95  # [rad] wrist flexion / extension range
MIN_HAND_SEPARATION = 0.17  # [m] smallest |x| of each wrist's centre in two-handed signs
_HANDSHAPES = {h.name: h for h in ph.HANDSHAPES}


@functools.cache
def _handshape_pose(name: str, side: str) -> np.ndarray:
    pose = _HANDSHAPES[name].pose(side)
    pose.setflags(write=False)
    return pose


def handshape_pose(name: str, side: str) -> np.ndarray:
    """(45,) flat-relative pose of handshape ``name`` on ``side`` (cached, read-only)."""
    return _handshape_pose(name, side)


def soft_limit(x: np.ndarray, *, knee: float, limit: float) -> np.ndarray:
    """Identity on [-knee, knee], then a tanh saturation that never exceeds +-limit."""
    x = np.asarray(x, dtype=np.float64)
    ax = np.abs(x)
    span = limit - knee
    sat = knee + span * np.tanh((ax - knee) / span)
    return np.where(ax <= knee, x, np.sign(x) * sat)


def min_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk easing 10u^3 - 15u^4 + 6u^5 on [0, 1] (zero velocity/acceleration ends)."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u * u)


@dataclass
class Signer:
    """Per-rendering variation. ``canonical()`` is the variation-free signer.

    Attributes:
        sign_time: multiplies sign durations (> 1 is slower).
        transition_time: multiplies transition durations.
        amplitude: multiplies movement sizes.
        location_offset: (3,) added to every wrist target (dominant side; mirrored) [m].
        location_jitter: std of a per-sign extra offset [m].
        hand_offset: (45,) flat-relative offset added to every handshape (right side) [rad].
        handshape_jitter: std of a per-sign handshape offset [rad].
        neck_pitch, head_pitch, neck_roll: posture [rad] (pitch > 0 leans forward).
        twist_offset: added to every forearm twist [rad].
        elbow_hint: (3,) preferred elbow direction (left-arm convention, see ``solve_arm``).
        hold_frames: frames held before and after each sign's movement.
        idle_phase: phase of the slow idle sway of the head [rad].
        collar_left, collar_right: (3,) collar (shoulder girdle) axis-angles [rad], as stored
            in the 133-D format (the IK moves the shoulders with them).
    """

    sign_time: float = 1.0
    transition_time: float = 1.0
    amplitude: float = 1.0
    location_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    location_jitter: float = 0.0
    hand_offset: np.ndarray = field(default_factory=lambda: np.zeros(45))
    handshape_jitter: float = 0.0
    neck_pitch: float = 0.05
    head_pitch: float = 0.0
    neck_roll: float = 0.0
    twist_offset: float = 0.0
    elbow_hint: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_ELBOW_HINT))
    hold_frames: int = 2
    idle_phase: float = 0.0
    collar_left: np.ndarray = field(default_factory=lambda: np.zeros(3))
    collar_right: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def canonical(cls) -> Signer:
        """No variation (used for the sign-distance check and the canonical dictionary)."""
        return cls()

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Signer:
        """A random signer: tempo 0.85-1.2, amplitude 0.8-1.2, offsets of a few cm / rad."""
        return cls(
            sign_time=float(rng.uniform(0.85, 1.2)),
            transition_time=float(rng.uniform(0.8, 1.25)),
            amplitude=float(rng.uniform(0.8, 1.2)),
            location_offset=rng.normal(0.0, [0.015, 0.015, 0.02]),
            location_jitter=float(rng.uniform(0.003, 0.01)),
            hand_offset=rng.normal(0.0, 0.04, 45),
            handshape_jitter=float(rng.uniform(0.01, 0.04)),
            neck_pitch=float(rng.uniform(0.0, 0.15)),
            head_pitch=float(rng.uniform(-0.05, 0.1)),
            neck_roll=float(rng.normal(0.0, 0.03)),
            twist_offset=float(rng.normal(0.0, 0.08)),
            elbow_hint=np.array(DEFAULT_ELBOW_HINT) + rng.normal(0.0, [0.1, 0.0, 0.1]),
            hold_frames=int(rng.integers(1, 4)),
            idle_phase=float(rng.uniform(0, 2 * np.pi)),
            collar_left=(collar := rng.normal(0.0, 0.04, 3)),
            collar_right=collar * MIRROR + rng.normal(0.0, 0.015, 3),
        )


@dataclass
class Segment:
    """Per-frame states of one segment: right (dominant) and left hands, face, head.

    ``pos_*`` (n, 3) wrist targets [m]; ``twist_*``, ``flex_*`` (n,) [rad]; ``shape_*`` (n, 45)
    flat-relative hand poses of that side [rad]; ``face`` (n, 13) jaw + expression;
    ``head`` (n, 6) neck + head axis-angle added to the posture [rad]; ``elbow`` (n, 3) the
    signer's elbow hint and ``collar`` (n, 6) left + right collar axis-angles [rad] (both
    filled by :func:`with_signer`).
    """

    pos_r: np.ndarray
    twist_r: np.ndarray
    flex_r: np.ndarray
    shape_r: np.ndarray
    pos_l: np.ndarray
    twist_l: np.ndarray
    flex_l: np.ndarray
    shape_l: np.ndarray
    face: np.ndarray
    head: np.ndarray
    elbow: np.ndarray | None = None
    collar: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of frames."""
        return int(self.pos_r.shape[0])

    def arrays(self) -> dict[str, np.ndarray]:
        """The per-frame fields (those that are set)."""
        return {k: v for k, v in self.__dict__.items() if v is not None}

    def frame(self, i: int) -> Segment:
        """A one-frame segment holding frame ``i``."""
        return Segment(**{k: v[i : i + 1].copy() for k, v in self.arrays().items()})

    @staticmethod
    def concat(segments: list[Segment]) -> Segment:
        """Concatenate along time."""
        keys = segments[0].arrays().keys()
        return Segment(**{k: np.concatenate([s.__dict__[k] for s in segments]) for k in keys})


def _constant(n: int, value: np.ndarray | float) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    return np.broadcast_to(v, (n, *v.shape)).copy()


def rest_segment(n: int, signer: Signer) -> Segment:
    """Both hands lowered in front of the thighs, relaxed (``n`` frames)."""
    rest = np.array(ph.REST_LOCATION) + signer.location_offset * 0.5
    relaxed = ph.REST_HANDSHAPE.pose("right")
    return Segment(
        pos_r=_constant(n, rest),
        twist_r=_constant(n, 0.0),
        flex_r=_constant(n, 0.0),
        shape_r=_constant(n, relaxed + signer.hand_offset),
        pos_l=_constant(n, rest * _XM),
        twist_l=_constant(n, 0.0),
        flex_l=_constant(n, 0.0),
        shape_l=_constant(n, mirror_hand(relaxed + signer.hand_offset)),
        face=np.zeros((n, 13)),
        head=np.zeros((n, 6)),
    )


def _perp(d: np.ndarray) -> np.ndarray:
    ref = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
    p = ref - d * (ref @ d)
    return p / np.linalg.norm(p)


def _movement(sign: ph.Sign, u: np.ndarray, amp: float) -> tuple[np.ndarray, ...]:
    """(offset (n,3) [m], twist (n,), flex (n,), blend (n,), wiggle (n,)) of a movement."""
    n = u.shape[0]
    off = np.zeros((n, 3))
    twist = np.zeros(n)
    flex = np.zeros(n)
    blend = np.zeros(n)
    wiggle = np.zeros(n)
    s = min_jerk(u)
    d = np.array(ph.DIRECTIONS.get(sign.variant, (0.0, 0.0, 1.0)))
    d = d / np.linalg.norm(d)
    m = sign.movement
    if m == "hold":
        off = 0.01 * (s - 0.5)[:, None] * np.array([0.0, 0.0, 1.0])
    elif m == "straight":
        off = 0.13 * (s - 0.5)[:, None] * d
    elif m == "arc":
        off = 0.12 * (s - 0.5)[:, None] * d + 0.05 * np.sin(np.pi * s)[:, None] * _perp(d)
    elif m == "circle":
        e1, e2 = (np.array(v) for v in ph.PLANES.get(sign.variant, ph.PLANES["frontal"]))
        th = 2 * np.pi * s
        off = 0.05 * ((np.cos(th) - 1)[:, None] * e1 + np.sin(th)[:, None] * e2)
    elif m == "repeat":
        off = 0.045 * (0.5 - 0.5 * np.cos(4 * np.pi * u))[:, None] * d
    elif m == "twist":
        twist = 0.7 * np.sin(3 * np.pi * u)
    elif m == "shake":
        off = 0.03 * np.sin(6 * np.pi * u)[:, None] * np.array([1.0, 0.0, 0.0])
    elif m == "nod":
        flex = 0.45 * np.sin(4 * np.pi * u)
    elif m == "wiggle":
        wiggle = np.sin(6 * np.pi * u)
        off = 0.03 * (s - 0.5)[:, None] * np.array([-1.0, 0.0, 0.0])
    elif m in ("open", "close"):
        blend = s
        off = 0.05 * (s - 0.5)[:, None] * d
    elif m == "zigzag":
        off = 0.03 * np.sin(4 * np.pi * u)[:, None] * np.array([1.0, 0.0, 0.0])
        off = off + 0.12 * (s - 0.5)[:, None] * np.array([0.0, -1.0, 0.0])
    else:
        raise ValueError(f"unknown movement {m!r}")
    return off * amp, twist * amp, flex * amp, blend, wiggle


def _wiggle_flex(w: np.ndarray) -> np.ndarray:
    """(n,) wiggle phase -> (n, 15) MCP flexion deltas, fingers a quarter cycle apart."""
    out = np.zeros((w.shape[0], 15))
    for k, f in enumerate(("index", "middle", "ring", "pinky")):
        phase = np.roll(w, 2 * k)  # frame shift ~ phase lag between fingers
        out[:, FINGER_JOINTS[f][0]] = 0.35 * phase
    return out


def _face_window(n: int, ramp: int = 3) -> np.ndarray:
    k = np.arange(n)
    return np.clip(np.minimum(k + 1, n - k) / ramp, 0.0, 1.0)


def _clamp_front(pos: np.ndarray) -> np.ndarray:
    pos = pos.copy()
    in_body = (pos[:, 1] > -0.05) & (np.abs(pos[:, 0]) < 0.2)
    pos[in_body, 2] = np.maximum(pos[in_body, 2], MIN_FORWARD)
    return pos


def sign_segment(sign: ph.Sign, signer: Signer, rng: np.random.Generator, *, fps: float) -> Segment:
    """Render one lexical sign (hold-in, movement, hold-out) for ``signer``."""
    kind = ph.MOVEMENTS[ph.MOVEMENT_INDEX[sign.movement]]
    n_move = max(4, round(fps * kind.duration * signer.sign_time * rng.uniform(0.92, 1.08)))
    h = signer.hold_frames
    n = n_move + 2 * h
    u = np.clip((np.arange(n) - h) / (n_move - 1), 0.0, 1.0)
    jitter = rng.normal(0.0, signer.location_jitter, 3)
    loc = np.array(ph.LOCATIONS[sign.location]) + signer.location_offset + jitter
    if sign.hands == "base":
        base_pos = np.array(ph.BASE_LOCATION) * _XM + signer.location_offset * _XM
        loc = base_pos * _XM + np.array([-0.02, 0.10, -0.01]) + jitter  # above the base palm
    off, dtw, dfl, blend, wig = _movement(sign, u, signer.amplitude)
    twist0, flex0 = ph.ORIENTATIONS[sign.orientation]
    shape_jit = rng.normal(0.0, signer.handshape_jitter, 45)

    def shape(side: str, blend_: np.ndarray, wig_: np.ndarray) -> np.ndarray:
        a = handshape_pose(sign.change[0] if sign.change else sign.handshape, side)
        b = handshape_pose(sign.change[1], side) if sign.change else a
        out = (1 - blend_)[:, None] * a + blend_[:, None] * b
        if wig_.any():
            out = out + hand_pose(_wiggle_flex(wig_), side=side)  # type: ignore[arg-type]
        extra = signer.hand_offset + shape_jit
        return out + (mirror_hand(extra) if side == "left" else extra)

    pos_r = loc + off
    if sign.hands in ("symmetric", "alternating"):
        # each hand stays on its own side so the two hands never interpenetrate
        loc = loc.copy()
        loc[0] = min(loc[0], -MIN_HAND_SEPARATION)
        pos_r = loc + off
        pos_r[:, 0] = np.minimum(pos_r[:, 0], -MIN_HAND_SEPARATION / 2)
        off = pos_r - loc
    if sign.hands == "base":  # act on top of the base hand, never through it
        pos_r[:, 1] = np.maximum(pos_r[:, 1], loc[1] - 0.01)
    seg = dict(
        pos_r=pos_r,
        twist_r=twist0 + signer.twist_offset + dtw,
        flex_r=flex0 + dfl,
        shape_r=shape("right", blend, wig),
    )
    if sign.hands in ("symmetric", "alternating"):
        if sign.hands == "alternating":
            off2, dtw2, dfl2, blend2, wig2 = _movement(sign, 1.0 - u, signer.amplitude)
        else:
            off2, dtw2, dfl2, blend2, wig2 = off, dtw, dfl, blend, wig
        pos_l = (loc + off2) * _XM
        pos_l[:, 0] = np.maximum(pos_l[:, 0], MIN_HAND_SEPARATION / 2)
        seg.update(
            pos_l=pos_l,
            twist_l=twist0 + signer.twist_offset + dtw2,
            flex_l=flex0 + dfl2,
            shape_l=shape("left", blend2, wig2),
        )
    elif sign.hands == "base":
        base_pose = handshape_pose(sign.base_handshape, "left")
        seg.update(
            pos_l=_constant(n, np.array(ph.BASE_LOCATION) * _XM + signer.location_offset * _XM),
            twist_l=_constant(n, 0.9),
            flex_l=_constant(n, 0.0),
            shape_l=_constant(n, base_pose + mirror_hand(signer.hand_offset)),
        )
    else:
        passive = np.array(ph.PASSIVE_LOCATION) + signer.location_offset * 0.5
        seg.update(
            pos_l=_constant(n, passive * _XM),
            twist_l=_constant(n, 0.2),
            flex_l=_constant(n, 0.0),
            shape_l=_constant(n, mirror_hand(ph.REST_HANDSHAPE.pose("right") + signer.hand_offset)),
        )
    jaw, expr = ph.NON_MANUALS[sign.non_manual]
    face = _face_window(n)[:, None] * np.r_[jaw, expr][None, :]
    return Segment(**seg, face=face, head=np.zeros((n, 6)))


def fingerspell_segment(
    letters: list[np.ndarray], signer: Signer, rng: np.random.Generator, *, fps: float
) -> Segment:
    """Fingerspell a word: one 45-D right-hand pose (133-D convention) per letter.

    The dominant hand sits beside the shoulder, palm forward, fingers up, drifting outward
    1.5 cm per letter; each letter is held ~0.25 s with 3-frame transitions; the other hand
    is passive.
    """
    hold = max(3, round(fps * 0.25 * signer.sign_time))
    tr = 3
    flat = [p.astype(np.float64) + BUILTIN_HAND_MEAN["right"] for p in letters]
    shapes = []
    for i, p in enumerate(flat):
        shapes.append(_constant(hold, p))
        if i + 1 < len(flat):
            w = min_jerk(np.arange(1, tr + 1) / (tr + 1))[:, None]
            shapes.append((1 - w) * p + w * flat[i + 1])
    shape_r = np.concatenate(shapes) + signer.hand_offset
    n = shape_r.shape[0]
    drift = np.linspace(0.0, 0.015 * (len(letters) - 1), n)
    pos = (
        np.array(ph.FINGERSPELL_LOCATION)
        + signer.location_offset
        + rng.normal(0, signer.location_jitter, 3)
    )
    pos_r = pos + drift[:, None] * np.array([-1.0, 0.0, 0.0])
    passive = np.array(ph.PASSIVE_LOCATION) + signer.location_offset * 0.5
    return Segment(
        pos_r=pos_r,
        twist_r=_constant(n, FINGERSPELL_TWIST + signer.twist_offset),
        flex_r=_constant(n, FINGERSPELL_FLEXION),
        shape_r=shape_r,
        pos_l=_constant(n, passive * _XM),
        twist_l=_constant(n, 0.2),
        flex_l=_constant(n, 0.0),
        shape_l=_constant(n, mirror_hand(ph.REST_HANDSHAPE.pose("right") + signer.hand_offset)),
        face=np.zeros((n, 13)),
        head=np.zeros((n, 6)),
    )


def transition(a: Segment, b: Segment, signer: Signer, *, fps: float) -> Segment:
    """Minimum-jerk in-between frames from the last frame of ``a`` to the first of ``b``."""
    last, first = a.frame(a.n - 1), b.frame(0)
    dist = max(np.linalg.norm(first.pos_r - last.pos_r), np.linalg.norm(first.pos_l - last.pos_l))
    n = int(np.clip(round(fps * (0.1 + 0.6 * dist) * signer.transition_time), 3, 12))
    w = min_jerk(np.arange(1, n + 1) / (n + 1))
    out = {}
    for k, va in last.arrays().items():
        vb = first.__dict__[k]
        wk = w.reshape(-1, *([1] * (va.ndim - 1)))
        out[k] = (1 - wk) * va + wk * vb
    return Segment(**out)


def sentence_head_and_face(
    seg: Segment,
    *,
    marker: str,
    bounds: list[tuple[int, int]],
    neg_span: tuple[int, int] | None,
    signer: Signer,
    fps: float,
) -> None:
    """Add posture, idle sway and the sentence non-manual marker to ``seg`` (in place).

    ``bounds`` are the (start, end) frames of the signed part; ``neg_span`` the frames of NOT.
    """
    n = seg.n
    t = np.arange(n) / fps
    seg.head[:, 0] += signer.neck_pitch + 0.015 * np.sin(2 * np.pi * 0.3 * t + signer.idle_phase)
    seg.head[:, 2] += signer.neck_roll
    seg.head[:, 3] += signer.head_pitch + 0.01 * np.sin(
        2 * np.pi * 0.45 * t + 2 * signer.idle_phase
    )
    seg.head[:, 4] += 0.015 * np.sin(2 * np.pi * 0.2 * t + 3 * signer.idle_phase)
    if not bounds:
        return
    s0, s1 = bounds[0][0], bounds[-1][1]
    k = np.arange(n)
    if marker == "yn":
        w = np.clip(np.minimum(k - s0 + 1, s1 - k) / 5, 0, 1)
        jaw, expr = ph.NON_MANUALS[ph.QUESTION_YN]
        seg.face += w[:, None] * np.r_[jaw, expr]
        seg.head[:, 0] += 0.10 * w
        seg.head[:, 3] += 0.06 * w
    elif marker == "wh":
        mid = s0 + (s1 - s0) // 2
        w = np.clip(np.minimum(k - mid + 1, s1 - k) / 5, 0, 1)
        jaw, expr = ph.NON_MANUALS[ph.QUESTION_WH]
        seg.face += w[:, None] * np.r_[jaw, expr]
        seg.head[:, 3] += 0.08 * w
    elif marker == "neg" and neg_span is not None:
        a, b = neg_span
        w = np.clip(np.minimum(k - a + 1, b - k) / 3, 0, 1)
        seg.head[:, 1] += 0.2 * w * np.sin(2 * np.pi * 2.2 * t)
        jaw, expr = ph.NON_MANUALS["frown"]
        seg.face += w[:, None] * np.r_[jaw, expr]


def with_signer(seg: Segment, signer: Signer) -> Segment:
    """Set the per-frame elbow hint and collars of ``signer`` on ``seg`` (in place); return it."""
    seg.elbow = np.broadcast_to(signer.elbow_hint, (seg.n, 3)).copy()
    t = np.arange(seg.n)
    # breathing: 0.25 Hz at 24 fps, 0.01 rad of collar elevation
    sway = 0.01 * np.sin(2 * np.pi * 0.25 * t / 24.0 + signer.idle_phase)[:, None]
    collars = np.r_[signer.collar_left, signer.collar_right][None, :] + sway * [0, 0, 1, 0, 0, -1]
    seg.collar = collars
    return seg


def segment_to_motion_array(seg: Segment, signer: Signer | None = None) -> np.ndarray:
    """Solve the arm IK for every frame and pack the (T, 133) motion array.

    Elbow hints and collars are ``seg.elbow`` / ``seg.collar`` if set (so segments of several
    signers can be solved in one batch), else taken from ``signer`` (default canonical).
    """
    n = seg.n
    if seg.elbow is None:
        seg = with_signer(Segment(**seg.arrays()), signer if signer is not None else Signer())
    hint, collar = seg.elbow, seg.collar
    out = np.zeros((n, layout.DIM), np.float32)
    slots = {name: 3 * i for i, name in enumerate(layout.BODY_JOINT_NAMES)}
    for side, pos, tw, fl in (
        ("right", seg.pos_r, seg.twist_r, seg.flex_r),
        ("left", seg.pos_l, seg.twist_l, seg.flex_l),
    ):
        c = collar[:, :3] if side == "left" else collar[:, 3:]
        tw = soft_limit(tw, knee=1.2, limit=TWIST_LIMIT)
        fl = soft_limit(fl, knee=0.7, limit=FLEXION_LIMIT)
        ik = solve_arm(
            _clamp_front(pos), side=side, twist=tw, flexion=fl, elbow_hint=hint, collar=c
        )
        i = slots[f"{side}_collar"]
        out[:, i : i + 3] = c
        for joint in ("shoulder", "elbow", "wrist"):
            i = slots[f"{side}_{joint}"]
            out[:, i : i + 3] = ik[joint]
    out[:, slots["neck"] : slots["neck"] + 3] = seg.head[:, :3]
    out[:, slots["head"] : slots["head"] + 3] = seg.head[:, 3:]
    out[:, layout.RIGHT_HAND] = seg.shape_r - BUILTIN_HAND_MEAN["right"]
    out[:, layout.LEFT_HAND] = seg.shape_l - BUILTIN_HAND_MEAN["left"]
    out[:, layout.FACE] = seg.face
    return out


def solve_batched(segments: list[Segment], *, max_frames: int = 20000) -> list[np.ndarray]:
    """IK for many timelines at once (each must carry its ``elbow`` hint) -> (T_i, 133) arrays."""
    out: list[np.ndarray] = []
    i = 0
    while i < len(segments):
        j, frames = i, 0
        while j < len(segments) and (j == i or frames + segments[j].n <= max_frames):
            frames += segments[j].n
            j += 1
        data = segment_to_motion_array(Segment.concat(segments[i:j]))
        cuts = np.cumsum([s.n for s in segments[i:j]])[:-1]
        out += np.split(data, cuts)
        i = j
    return out
