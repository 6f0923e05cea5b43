"""Words as the sign dictionary keys them (paper sec. 3.2, lexical matching).

One definition, shared by the dictionary loader, the retrieval cues, the fingerspelling plan
and the baselines, so that a word is found or not found the same way everywhere.
"""

from __future__ import annotations

import re

__all__ = ["normalize_word"]

_NON_ALNUM = re.compile(r"[^A-Z0-9]")


def normalize_word(word: str) -> str:
    """Upper-case ASCII-alphanumeric form of ``word``: upper-cased first (``"straße"`` ->
    ``"STRASSE"``), then every character other than A-Z and 0-9 dropped (accents,
    apostrophes, hyphens, punctuation: ``"don't"`` -> ``"DONT"``, ``"Zoë"`` -> ``"ZO"``)."""
    return _NON_ALNUM.sub("", word.upper())
