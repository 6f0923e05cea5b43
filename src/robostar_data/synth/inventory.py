"""Word -> sign assignment: a deterministic, seeded sign inventory for the lexicon.

Each word gets a :class:`phonology.Sign`. A few signs are fixed by hand (pronouns point,
emotion adjectives carry their facial expression); the rest are drawn from the phonological
inventories with weights (neutral space and the common handshapes are frequent, as in real
lexicons). A drawn sign is rejected while its parameter tuple (handshape, location,
movement + variant, orientation, hands) agrees with an earlier sign in more than
``max_shared`` of the 5 parameters, so every pair of signs differs in at least two
parameters; :func:`corpus.distinct_inventory` then re-draws signs whose rendered hand
keypoints lie closer than 3 cm (RMS) to an earlier sign.
"""

from __future__ import annotations

import numpy as np

from robostar_data.synth import phonology as ph

_HANDSHAPE_WEIGHT = {
    "B": 3,
    "5": 3,
    "1": 3,
    "A": 2,
    "S": 2,
    "C": 2,
    "O": 2,
    "V": 2,
    "open-B": 2,
    "flat-O": 2,
}
_LOCATION_WEIGHT = {
    "neutral": 5,
    "neutral_low": 2,
    "neutral_high": 2,
    "neutral_side": 2,
    "chest": 2,
}
_HANDS_P = {"one": 0.55, "symmetric": 0.2, "alternating": 0.1, "base": 0.15}

FIXED_SIGNS = {
    "i": ("1", "chest", "repeat", "back", "palm_in_flexed", "one"),
    "you": ("1", "neutral", "straight", "forward", "palm_down", "one"),
    "he": ("1", "neutral_side", "straight", "out", "palm_down_in", "one"),
    "she": ("1", "neutral_side", "repeat", "out", "palm_down_in", "one"),
    "we": ("1", "chest", "arc", "in", "palm_in", "one"),
    "they": ("1", "neutral_side", "circle", "horizontal", "palm_down", "one"),
    "my": ("B", "chest", "hold", "", "palm_in_flexed", "one"),
    "your": ("B", "neutral", "straight", "forward", "palm_in_extended", "one"),
    "his": ("B", "neutral_side", "straight", "out", "palm_in_extended", "one"),
    "her": ("B", "neutral_side", "repeat", "out", "palm_in_extended", "one"),
    "our": ("B", "chest", "arc", "in", "palm_in", "one"),
    "their": ("B", "neutral_side", "circle", "horizontal", "palm_in_extended", "one"),
}
_EMOTION = {
    "happy": "smile", "sad": "frown", "angry": "brow_furrow", "excited": "smile",
    "scared": "brow_raise",
    "proud": "smile", "bored": "frown", "funny": "smile", "tired": "frown", "sick": "frown",
    "delicious": "smile", "sour": "puff", "surprised": "brow_raise", "worry": "brow_furrow",
    "laugh": "smile", "cry": "frown", "smile": "smile",
}  # fmt: skip


def _weighted(rng: np.random.Generator, names: list[str], weights: dict[str, float]) -> str:
    w = np.array([weights.get(n, 1.0) for n in names], dtype=np.float64)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def _draw(word: str, rng: np.random.Generator) -> ph.Sign:
    movement = ph.MOVEMENTS[int(rng.integers(len(ph.MOVEMENTS)))]
    variant = ""
    if movement.variant == "direction":
        variant = list(ph.DIRECTIONS)[int(rng.integers(len(ph.DIRECTIONS)))]
    elif movement.variant == "plane":
        variant = list(ph.PLANES)[int(rng.integers(len(ph.PLANES)))]
    change = None
    if movement.name in ("open", "close"):
        pairs = ph.OPENINGS if movement.name == "open" else ph.CLOSINGS
        change = pairs[int(rng.integers(len(pairs)))]
        handshape = change[0]
    else:
        handshape = _weighted(rng, [h.name for h in ph.HANDSHAPES], _HANDSHAPE_WEIGHT)
    location = _weighted(rng, list(ph.LOCATIONS), _LOCATION_WEIGHT)
    hands = str(rng.choice(list(_HANDS_P), p=list(_HANDS_P.values())))
    if location in ("shoulder_contra",) and hands != "one":
        hands = "one"  # both hands crossing to the opposite shoulders collide
    base = ""
    if hands == "base":
        base = ph.BASE_HANDSHAPES[int(rng.integers(len(ph.BASE_HANDSHAPES)))]
        location = "neutral"  # the dominant hand acts on the base hand
    orientation = list(ph.ORIENTATIONS)[int(rng.integers(len(ph.ORIENTATIONS)))]
    nm = _EMOTION.get(word, "none")
    if nm == "none" and rng.random() < 0.06:
        nm = str(rng.choice(["mouth_open", "puff"]))
    return ph.Sign(
        word, handshape, location, movement.name, variant, orientation, hands, base, nm, change
    )


def draw_distinct(
    word: str, rng: np.random.Generator, keys: list[tuple[str, ...]], *, max_shared: int = 3
) -> ph.Sign:
    """Draw a sign for ``word`` sharing at most ``max_shared`` parameters with every key."""
    for _ in range(500):
        sign = _draw(word, rng)
        k = sign.key()
        if all(sum(a == b for a, b in zip(k, o, strict=True)) <= max_shared for o in keys):
            return sign
    raise RuntimeError(f"no distinct sign found for word {word!r}")


def build_inventory(
    words: tuple[str, ...] | list[str], *, seed: int = 0, max_shared: int = 3
) -> dict[str, ph.Sign]:
    """Assign a sign to every word (deterministic for a given ``seed`` and word list).

    Raises:
        RuntimeError: when no sufficiently distinct sign can be drawn for a word.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5167]))
    signs: dict[str, ph.Sign] = {}
    keys: list[tuple[str, ...]] = []
    for word in words:
        if word in FIXED_SIGNS:
            hs, loc, mov, var, ori, hands = FIXED_SIGNS[word]
            sign = ph.Sign(word, hs, loc, mov, var, ori, hands)
        else:
            sign = draw_distinct(word, rng, keys, max_shared=max_shared)
        signs[word] = sign
        keys.append(sign.key())
    return signs
