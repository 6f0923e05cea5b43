"""The ASL manual alphabet as data: letter handshapes, digits, and what a word spells.

The alphabet (:class:`FingerspellingAlphabet`, shipped as ``robostar_core/assets/
fingerspelling_ase.npz``) holds one right-hand pose per letter A-Z, fitted to the MediaPipe
hand landmarks of the ASL fingerspelling lexicon of sign.mt's ``spoken-to-signed`` package
(``robostar_data.synth.alphabet_fit`` fits and rewrites it). :func:`spelling`
turns a word into handshape symbols: letters A-Z; the digits 0, 2, 6 and 9 use the letter of
the same ASL handshape (0 = O, 2 = V, 6 = W, 9 = F, see Lifeprint's "ASL numbers" pages); the
other digits, whose handshapes the alphabet data lacks, are spelled by name (3 -> T-H-R-E-E);
anything else (apostrophes, hyphens) is skipped.
"""

from __future__ import annotations

import functools
import string
import unicodedata
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robostar_core.motion.errors import FingerspellingError

__all__ = [
    "DIGIT_HANDSHAPES",
    "DIGIT_NAMES",
    "LETTERS",
    "MOVEMENT_LETTERS",
    "SHIPPED_ALPHABET",
    "FingerspellingAlphabet",
    "default_alphabet",
    "spellable",
    "spelling",
]

LETTERS = tuple(string.ascii_uppercase)
MOVEMENT_LETTERS = frozenset({"J", "Z"})
"""Letters made with a movement (J: the I handshape, Z: the index handshape)."""
DIGIT_HANDSHAPES = {"0": "O", "2": "V", "6": "W", "9": "F"}
"""Digits whose ASL handshape is a letter's (Lifeprint, "ASL numbers")."""
DIGIT_NAMES = {
    "1": "ONE",
    "3": "THREE",
    "4": "FOUR",
    "5": "FIVE",
    "7": "SEVEN",
    "8": "EIGHT",
}
"""Digits spelled by name (their handshapes are not in the alphabet data)."""
SHIPPED_ALPHABET = Path(__file__).resolve().parents[2] / "assets" / "fingerspelling_ase.npz"


@dataclass
class FingerspellingAlphabet:
    """Right-hand poses for A-Z fitted from real landmarks.

    Attributes:
        poses: letter -> (45,) right-hand pose (133-D convention: relative to the mean hand).
        rmse_mm: letter -> fit RMS error [mm].
        max_mm: letter -> largest point error [mm].
    """

    poses: dict[str, np.ndarray]
    rmse_mm: dict[str, float]
    max_mm: dict[str, float]

    @property
    def mean_rmse_mm(self) -> float:
        """Mean of the per-letter RMS errors [mm]."""
        return float(np.mean(list(self.rmse_mm.values())))

    def save(self, path: str | Path) -> None:
        """Write the alphabet to an ``.npz`` file."""
        np.savez(
            Path(path),
            letters=np.array(LETTERS),
            poses=np.stack([self.poses[c] for c in LETTERS]),
            rmse_mm=np.array([self.rmse_mm[c] for c in LETTERS]),
            max_mm=np.array([self.max_mm[c] for c in LETTERS]),
        )

    @classmethod
    def load(cls, path: str | Path) -> FingerspellingAlphabet:
        """Read a file written by :meth:`save`.

        Raises:
            FingerspellingError: the file is missing, unreadable or lacks a letter.
        """
        try:
            with np.load(Path(path)) as f:
                letters = [str(c) for c in f["letters"]]
                out = cls(
                    poses={c: f["poses"][i].astype(np.float32) for i, c in enumerate(letters)},
                    rmse_mm={c: float(f["rmse_mm"][i]) for i, c in enumerate(letters)},
                    max_mm={c: float(f["max_mm"][i]) for i, c in enumerate(letters)},
                )
        except (OSError, KeyError, ValueError) as exc:
            raise FingerspellingError(
                f"cannot read fingerspelling alphabet {path}: {exc}"
            ) from None
        missing = [c for c in LETTERS if c not in out.poses]
        if missing or any(p.shape != (45,) for p in out.poses.values()):
            raise FingerspellingError(f"{path}: letters {missing} missing or poses not (45,)")
        return out


@functools.cache
def default_alphabet() -> FingerspellingAlphabet:
    """The shipped A-Z alphabet (:data:`SHIPPED_ALPHABET`)."""
    return FingerspellingAlphabet.load(SHIPPED_ALPHABET)


def _latin(word: str) -> str:
    """Upper case with accents and ligatures reduced to A-Z where Unicode says how
    (``Zoë -> ZOE``, ``ß -> SS``, ``æ -> AE`` via NFKD and upper-casing)."""
    decomposed = unicodedata.normalize("NFKD", str(word))
    base = "".join(c for c in decomposed if not unicodedata.combining(c))
    return base.upper().replace("Æ", "AE").replace("Ø", "O").replace("Œ", "OE")


def spelling(word: str) -> tuple[str, ...]:
    """The handshape symbols of ``word``: letters (accents dropped), the digits 0 2 6 9, other
    digits by name; anything else is skipped.

    Raises:
        FingerspellingError: ``word`` has no letter or digit.
    """
    out: list[str] = []
    for ch in _latin(word):
        if ch in DIGIT_HANDSHAPES:
            out.append(ch)
        elif ch in DIGIT_NAMES:
            out.extend(DIGIT_NAMES[ch])
        elif "A" <= ch <= "Z":
            out.append(ch)
    if not out:
        raise FingerspellingError(f"cannot fingerspell {word!r}: no letter or digit")
    return tuple(out)


def spellable(word: str) -> bool:
    """True if :func:`spelling` has something to spell in ``word``."""
    return any("A" <= c <= "Z" or "0" <= c <= "9" for c in _latin(word))
