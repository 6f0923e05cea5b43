"""SynthSign phonology: handshapes, locations, movements, palm orientations, non-manuals.

A sign is a tuple of phonological parameters, as in sign-language linguistics (Stokoe's
parameters plus non-manual markers):

* handshape: one of :data:`HANDSHAPES` (28 configurations, ASL-inspired names), each a set of
  joint flexions / finger spreads / thumb opposition turned into a 45-D hand pose by
  :func:`motion.hand.hand_pose` (flat-relative);
* location: one of :data:`LOCATIONS`, a wrist target in the body frame [m] (SMPL-X frame,
  pelvis at the origin; given for the dominant = right hand, mirrored for the left);
* movement: one of :data:`MOVEMENTS` (hold, straight, arc, circle, repeated tap, twist,
  shake, nod, finger wiggle, opening, closing, zigzag) with a direction or plane;
* palm orientation: forearm twist (supination > 0) and wrist flexion [rad], see
  :data:`ORIENTATIONS`;
* hands: one-handed, symmetric (mirrored), alternating (mirrored, half a cycle apart), or
  on a static base hand;
* non-manual marker: an optional facial expression / mouth pattern (:data:`NON_MANUALS`).

Locations were chosen from the built-in skeleton's rest landmarks (:mod:`motion.fk`): nose at
(0, 0.63, 0.10), neck (-0.02, 0.46, -0.04), shoulders (+-0.16, 0.44, -0.03), chest front
surface at z ~ 0.10 [m]: every wrist target lies 12-35 cm in front of the torso or face.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from robostar_core.motion import fingerspelling
from robostar_core.motion.hand import FINGER_JOINTS, FINGERS, hand_pose


@dataclass(frozen=True)
class Handshape:
    """A hand configuration: per-finger (MCP, PIP, DIP) flexion [rad], spreads, thumb.

    ``fingers`` maps index/middle/ring/pinky to (mcp, pip, dip); ``thumb`` is (thumb1,
    thumb2, thumb3) flexion; ``spread`` is (thumb, index, middle, ring, pinky) abduction.
    """

    name: str
    fingers: dict[str, tuple[float, float, float]]
    thumb: tuple[float, float, float]
    opposition: float
    spread: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def pose(self, side: str = "right") -> np.ndarray:
        """(45,) flat-relative hand pose [rad] of ``side``."""
        flex = np.zeros(15)
        for finger in FINGERS:
            angles = self.thumb if finger == "thumb" else self.fingers[finger]
            for j, a in zip(FINGER_JOINTS[finger], angles, strict=True):
                flex[j] = a
        return hand_pose(
            flex,
            abduction=np.array(self.spread),
            thumb_opposition=self.opposition,
            side=side,  # type: ignore[arg-type]
        )


_STRAIGHT = (0.0, 0.0, 0.0)
_CLOSED = (1.45, 1.6, 1.0)
_CURVED = (0.55, 0.7, 0.35)
_HOOK = (0.1, 1.5, 1.1)
_BENT = (1.4, 0.05, 0.05)
_TUCK = (0.9, 0.6, 0.7)  # thumb folded across the palm (thumb1-3 flexion)
_THUMB_OUT = (0.0, 0.0, 0.05)
_THUMB_SIDE = (0.35, 0.2, 0.2)


def _hs(name, i, m, r, p, thumb, opp, spread=(0, 0, 0, 0, 0)) -> Handshape:
    return Handshape(name, {"index": i, "middle": m, "ring": r, "pinky": p}, thumb, opp, spread)


HANDSHAPES: Final[tuple[Handshape, ...]] = (
    _hs("A", _CLOSED, _CLOSED, _CLOSED, _CLOSED, _THUMB_SIDE, 0.2),
    _hs("S", _CLOSED, _CLOSED, _CLOSED, _CLOSED, _TUCK, 1.0),
    _hs("B", _STRAIGHT, _STRAIGHT, _STRAIGHT, _STRAIGHT, _TUCK, 1.1),
    _hs("open-B", _STRAIGHT, _STRAIGHT, _STRAIGHT, _STRAIGHT, _THUMB_OUT, -0.1, (0.35, 0, 0, 0, 0)),
    _hs(
        "5", _STRAIGHT, _STRAIGHT, _STRAIGHT, _STRAIGHT, _THUMB_OUT, -0.2, (0.5, 0.3, 0, 0.3, 0.45)
    ),
    _hs("C", _CURVED, _CURVED, _CURVED, _CURVED, (0.2, 0.3, 0.2), 0.7),
    _hs(
        "O",
        (0.8, 0.95, 0.5),
        (0.8, 0.95, 0.5),
        (0.8, 0.95, 0.5),
        (0.8, 0.95, 0.5),
        (0.3, 0.4, 0.3),
        1.2,
    ),
    _hs("1", _STRAIGHT, _CLOSED, _CLOSED, _CLOSED, _TUCK, 1.0),
    _hs("L", _STRAIGHT, _CLOSED, _CLOSED, _CLOSED, _THUMB_OUT, -0.2, (0.5, 0, 0, 0, 0)),
    _hs("V", _STRAIGHT, _STRAIGHT, _CLOSED, _CLOSED, _TUCK, 1.0, (0, 0.3, -0.3, 0, 0)),
    _hs("U", _STRAIGHT, _STRAIGHT, _CLOSED, _CLOSED, _TUCK, 1.0, (0, -0.1, 0.1, 0, 0)),
    _hs("W", _STRAIGHT, _STRAIGHT, _STRAIGHT, _CLOSED, _TUCK, 1.0, (0, 0.3, 0, 0.4, 0)),
    _hs("Y", _CLOSED, _CLOSED, _CLOSED, _STRAIGHT, _THUMB_OUT, -0.2, (0.5, 0, 0, 0, 0.5)),
    _hs("I", _CLOSED, _CLOSED, _CLOSED, _STRAIGHT, _TUCK, 1.0),
    _hs("X", _HOOK, _CLOSED, _CLOSED, _CLOSED, _TUCK, 0.9),
    _hs("bent-B", _BENT, _BENT, _BENT, _BENT, _THUMB_SIDE, 0.3),
    _hs("claw-5", _HOOK, _HOOK, _HOOK, _HOOK, (0.1, 0.5, 0.6), 0.0, (0.4, 0.3, 0, 0.3, 0.45)),
    _hs(
        "F",
        (0.75, 0.9, 0.5),
        _STRAIGHT,
        _STRAIGHT,
        _STRAIGHT,
        (0.3, 0.4, 0.3),
        1.1,
        (0, 0, 0, 0.25, 0.4),
    ),
    _hs("3", _STRAIGHT, _STRAIGHT, _CLOSED, _CLOSED, _THUMB_OUT, -0.2, (0.5, 0.3, -0.3, 0, 0)),
    _hs("R", _STRAIGHT, (0.35, 0.2, 0.1), _CLOSED, _CLOSED, _TUCK, 1.0, (0, -0.35, 0.35, 0, 0)),
    _hs(
        "E",
        (0.3, 1.7, 1.3),
        (0.3, 1.7, 1.3),
        (0.3, 1.7, 1.3),
        (0.3, 1.7, 1.3),
        (0.8, 0.9, 0.6),
        1.3,
    ),
    _hs("ILY", _STRAIGHT, _CLOSED, _CLOSED, _STRAIGHT, _THUMB_OUT, -0.2, (0.5, 0.2, 0, 0, 0.5)),
    _hs(
        "flat-O",
        (1.1, 0.25, 0.1),
        (1.1, 0.25, 0.1),
        (1.1, 0.25, 0.1),
        (1.1, 0.25, 0.1),
        (0.1, 0.2, 0.1),
        1.1,
    ),
    _hs(
        "bent-V",
        (0.3, 1.3, 0.9),
        (0.3, 1.3, 0.9),
        _CLOSED,
        _CLOSED,
        _TUCK,
        1.0,
        (0, 0.3, -0.3, 0, 0),
    ),
    _hs(
        "open-8",
        _STRAIGHT,
        (1.1, 0.3, 0.1),
        _STRAIGHT,
        _STRAIGHT,
        (0.1, 0.2, 0.1),
        0.9,
        (0.4, 0.3, 0, 0.3, 0.45),
    ),
    _hs("baby-O", (0.85, 0.95, 0.5), _CLOSED, _CLOSED, _CLOSED, (0.3, 0.4, 0.3), 1.1),
    _hs(
        "G", (0.0, 0.1, 0.1), _CLOSED, _CLOSED, _CLOSED, (0.0, 0.05, 0.05), 0.35, (0.1, 0, 0, 0, 0)
    ),
    _hs("T", (1.2, 1.3, 0.8), _CLOSED, _CLOSED, _CLOSED, (0.5, 0.3, 0.1), 0.8),
)
"""28 distinct hand configurations (named after the ASL handshapes they resemble)."""

HANDSHAPE_INDEX: Final = {h.name: i for i, h in enumerate(HANDSHAPES)}
REST_HANDSHAPE: Final = _hs(
    "rest",
    (0.3, 0.45, 0.2),
    (0.35, 0.5, 0.22),
    (0.4, 0.5, 0.22),
    (0.45, 0.45, 0.2),
    (0.1, 0.15, 0.2),
    0.35,
)

# Wrist targets for the dominant (right, x < 0) hand [m], body frame, pelvis at the origin.
LOCATIONS: Final[dict[str, tuple[float, float, float]]] = {
    "neutral": (-0.08, 0.20, 0.33),
    "neutral_low": (-0.10, 0.08, 0.30),
    "neutral_high": (-0.08, 0.36, 0.32),
    "neutral_side": (-0.26, 0.18, 0.27),
    "chest": (-0.06, 0.30, 0.24),
    "stomach": (-0.07, 0.10, 0.25),
    "chin": (-0.03, 0.50, 0.23),
    "mouth": (-0.03, 0.54, 0.25),
    "nose": (-0.04, 0.59, 0.25),
    "forehead": (-0.05, 0.66, 0.23),
    "cheek": (-0.11, 0.57, 0.19),
    "temple": (-0.15, 0.64, 0.14),
    "shoulder_contra": (0.04, 0.37, 0.22),
    "shoulder_ipsi": (-0.17, 0.38, 0.21),
}
REST_LOCATION: Final = (-0.15, -0.07, 0.19)  # hands lowered in front of the thighs
PASSIVE_LOCATION: Final = (-0.13, 0.03, 0.22)  # inactive hand during one-handed signs
BASE_LOCATION: Final = (-0.04, 0.13, 0.31)  # non-dominant base hand (mirrored to x > 0)
FINGERSPELL_LOCATION: Final = fingerspelling.FINGERSPELL_LOCATION  # beside the shoulder

# unit directions in dominant-side coordinates: "out" = away from the midline
DIRECTIONS: Final[dict[str, tuple[float, float, float]]] = {
    "forward": (0.0, 0.0, 1.0),
    "up": (0.0, 1.0, 0.0),
    "down": (0.0, -1.0, 0.0),
    "out": (-1.0, 0.0, 0.0),
    "in": (1.0, 0.0, 0.0),
    "back": (0.0, 0.0, -1.0),
    "diag_up_out": (-0.7, 0.7, 0.0),
    "diag_down_in": (0.7, -0.7, 0.0),
}
PLANES: Final[dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]]] = {
    "frontal": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "horizontal": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "sagittal": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
}


@dataclass(frozen=True)
class MovementKind:
    """A movement family: base duration [s] and which parameter selects its variant."""

    name: str
    duration: float
    variant: str  # "direction", "plane" or "none"


MOVEMENTS: Final[tuple[MovementKind, ...]] = (
    MovementKind("hold", 0.45, "none"),
    MovementKind("straight", 0.50, "direction"),
    MovementKind("arc", 0.60, "direction"),
    MovementKind("circle", 0.75, "plane"),
    MovementKind("repeat", 0.70, "direction"),
    MovementKind("twist", 0.60, "none"),
    MovementKind("shake", 0.70, "none"),
    MovementKind("nod", 0.60, "none"),
    MovementKind("wiggle", 0.75, "none"),
    MovementKind("open", 0.55, "direction"),
    MovementKind("close", 0.55, "direction"),
    MovementKind("zigzag", 0.75, "none"),
)
MOVEMENT_INDEX: Final = {m.name: i for i, m in enumerate(MOVEMENTS)}
# opening / closing handshape changes: start -> end handshape names
OPENINGS: Final = (("S", "5"), ("flat-O", "open-B"), ("O", "5"), ("baby-O", "L"), ("A", "open-B"))
CLOSINGS: Final = tuple((b, a) for a, b in OPENINGS)

# palm orientations: (forearm twist [rad], supination > 0; wrist flexion [rad], palm-ward > 0)
ORIENTATIONS: Final[dict[str, tuple[float, float]]] = {
    "palm_down": (-1.3, 0.0),
    "palm_down_in": (-0.7, 0.0),
    "palm_in": (0.0, 0.0),
    "palm_up_in": (0.8, 0.0),
    "palm_up": (1.5, 0.0),
    "palm_down_flexed": (-1.3, 0.45),
    "palm_in_flexed": (0.0, 0.45),
    "palm_up_flexed": (1.5, 0.4),
    "palm_down_extended": (-1.3, -0.45),
    "palm_in_extended": (0.0, -0.45),
    "palm_up_in_extended": (0.8, -0.4),
}

HANDEDNESS: Final = ("one", "symmetric", "alternating", "base")
BASE_HANDSHAPES: Final = ("B", "open-B", "5", "S", "1", "C")

# Non-manual markers: (jaw axis-angle (3,) [rad], expression coefficients (10,)).
NON_MANUALS: Final[dict[str, tuple[tuple[float, ...], tuple[float, ...]]]] = {
    "none": ((0.0, 0.0, 0.0), (0.0,) * 10),
    "brow_raise": ((0.0, 0.0, 0.0), (1.5, 0.0, -0.8, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0)),
    "brow_furrow": ((0.0, 0.0, 0.0), (-1.5, 0.6, 0.8, 0.0, -0.4, 0.0, 0.0, 0.0, 0.0, 0.0)),
    "mouth_open": ((0.25, 0.0, 0.0), (0.0, 1.2, 0.0, -0.5, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0)),
    "smile": ((0.05, 0.0, 0.0), (0.5, -1.0, 0.0, 1.5, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0)),
    "frown": ((0.0, 0.0, 0.0), (-0.8, 0.0, 1.2, -1.2, 0.0, -0.5, 0.0, 0.3, 0.0, 0.0)),
    "puff": ((0.05, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 1.5, 0.0, -1.0, 0.0, 0.5, 0.0)),
}
QUESTION_WH: Final = "brow_furrow"  # sentence-level marker of wh-questions
QUESTION_YN: Final = "brow_raise"  # sentence-level marker of yes/no questions


@dataclass(frozen=True)
class Sign:
    """The phonological description of one lexical sign (dominant hand = right).

    Attributes:
        word: lexicon entry.
        handshape: handshape name (dominant hand).
        location: key of :data:`LOCATIONS`.
        movement: key of :data:`MOVEMENTS`.
        variant: direction or plane name of the movement ("" if none).
        orientation: key of :data:`ORIENTATIONS`.
        hands: one of :data:`HANDEDNESS`.
        base_handshape: non-dominant handshape for ``hands == "base"`` ("" otherwise).
        non_manual: key of :data:`NON_MANUALS`.
        change: (start, end) handshape names for opening/closing movements, else None.
    """

    word: str
    handshape: str
    location: str
    movement: str
    variant: str
    orientation: str
    hands: str
    base_handshape: str = ""
    non_manual: str = "none"
    change: tuple[str, str] | None = None

    def key(self) -> tuple[str, ...]:
        """The parameter tuple compared when checking that signs differ."""
        return (
            self.handshape,
            self.location,
            self.movement + ":" + self.variant,
            self.orientation,
            self.hands,
        )
