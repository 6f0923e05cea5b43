"""Sentence normalisation shared by the language model, the lexicon and the WER metric."""

from __future__ import annotations

import re
import unicodedata

__all__ = ["normalize", "words"]

_KEEP = re.compile(r"[^a-z0-9' ]+")
_EDGE_APOSTROPHES = re.compile(r"(?<![a-z0-9])'|'(?![a-z0-9])")


def normalize(sentence: str) -> str:
    """Lower-case, ASCII-fold, drop punctuation (keep inner apostrophes), single spaces.

    "Don't stop - it's 5 o'clock!" -> "don't stop it's 5 o'clock". Hyphens and slashes
    separate words. The recognisers emit text in this same form.
    """
    s = unicodedata.normalize("NFKD", sentence).encode("ascii", "ignore").decode()
    s = s.lower().replace("-", " ").replace("/", " ").replace("\u2019", "'")
    s = _KEEP.sub(" ", s)
    s = _EDGE_APOSTROPHES.sub(" ", s)
    return " ".join(s.split())


def words(sentence: str) -> list[str]:
    """The normalised words of ``sentence`` (empty list for empty or punctuation-only text)."""
    return normalize(sentence).split()
