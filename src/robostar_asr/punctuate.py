"""Casing and sentence punctuation for a recogniser's lower-case, unpunctuated transcript.

pocketsphinx emits ``"my name is zoe where is the library"``-style text: lower case, no
punctuation. :func:`restore` makes it read as the sentence the user said, for the text topic,
bags and logs: the first word and the pronoun *I* (with its contractions) capitalised, known
names capitalised (the domain's names, e.g. SynthSign's fingerspelled ones), and a final
question mark when the sentence opens like a question (a wh-word, or an auxiliary verb
first), else a full stop. Text that already has capitals or final punctuation (a recogniser
that keeps them, such as Granite Speech) is left as it is apart from the capital first letter.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["QUESTION_OPENERS", "restore"]

_WH = ("what", "where", "when", "why", "who", "whom", "whose", "which", "how")
_AUX = (
    "is", "are", "am", "was", "were", "do", "does", "did", "can", "could", "will", "would",
    "shall", "should", "may", "might", "must", "have", "has", "had",
)  # fmt: skip
_NEGATED = tuple(w + "n't" for w in ("is", "are", "was", "were", "do", "does", "did", "could",
                                      "would", "should", "have", "has"))  # fmt: skip
QUESTION_OPENERS = frozenset((*_WH, *_AUX, *_NEGATED, "can't", "won't"))
"""First words that make an English sentence a question."""

_PRONOUN_I = {"i": "I", "i'm": "I'm", "i'll": "I'll", "i've": "I've", "i'd": "I'd"}


def restore(text: str, *, names: Iterable[str] = ()) -> str:
    """``text`` with casing and final punctuation restored (see the module docstring).

    ``names``: proper names to capitalise wherever they occur (matched case-insensitively).
    Empty or whitespace-only text gives ``""``.
    """
    words = text.split()
    if not words:
        return ""
    already = any(c.isupper() for c in text) or text.rstrip()[-1] in ".?!"
    if not already:
        proper = {n.lower(): n[:1].upper() + n[1:].lower() for n in names if n}
        words = [_PRONOUN_I.get(w, proper.get(w, w)) for w in words]
    words[0] = words[0][:1].upper() + words[0][1:]
    out = " ".join(words)
    if out[-1] not in ".?!":
        out += "?" if words[0].lower() in QUESTION_OPENERS else "."
    return out
