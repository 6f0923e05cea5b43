"""Pronunciation dictionary: the wheel's CMUdict plus espeak-ng pronunciations for the rest.

pocketsphinx's en-us acoustic model uses the 39 CMU (ARPAbet) phones without stress.
Words of the corpus missing from ``cmudict-en-us.dict`` get a pronunciation from espeak-ng
(``espeak-ng -q -v en-us --ipa --sep=_``): its IPA output is mapped phone by phone onto
CMU phones (``ipa_to_cmu``; stress and length marks dropped, longest match first).
"""

from __future__ import annotations

import shutil
import subprocess
import unicodedata
from collections.abc import Iterable, Mapping
from pathlib import Path

from robostar_asr.exceptions import PronunciationError

__all__ = [
    "CMU_PHONES",
    "IPA_TO_CMU",
    "build_dictionary",
    "cmudict_path",
    "espeak_pronunciations",
    "ipa_to_cmu",
    "load_dictionary",
    "write_dictionary",
]

Pronunciation = tuple[str, ...]

_CMU_PHONES_TEXT = (
    "AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K L M N NG OW OY P R S SH T TH "
    "UH UW V W Y Z ZH"
)
CMU_PHONES = frozenset(_CMU_PHONES_TEXT.split(" "))

# IPA (espeak-ng en-us output, stress/length marks removed) -> CMU phones.
IPA_TO_CMU: dict[str, Pronunciation] = {
    # diphthongs and r-coloured vowels first (longest match wins)
    "aɪ": ("AY",),
    "aʊ": ("AW",),
    "eɪ": ("EY",),
    "oʊ": ("OW",),
    "əʊ": ("OW",),
    "ɔɪ": ("OY",),
    "oɹ": ("AO", "R"),
    "ɔɹ": ("AO", "R"),
    "tʃ": ("CH",),
    "dʒ": ("JH",),
    "iə": ("IY", "AH"),
    # monophthongs
    "ɑ": ("AA",),
    "ɒ": ("AA",),
    "æ": ("AE",),
    "a": ("AE",),
    "ʌ": ("AH",),
    "ə": ("AH",),
    "ɐ": ("AH",),
    "ɚ": ("ER",),
    "ɜ": ("ER",),
    "ɝ": ("ER",),
    "ɛ": ("EH",),
    "e": ("EH",),
    "ɪ": ("IH",),
    "ᵻ": ("IH",),
    "i": ("IY",),
    "ɔ": ("AO",),
    "o": ("OW",),
    "ʊ": ("UH",),
    "u": ("UW",),
    "ɨ": ("IH",),
    # consonants
    "b": ("B",),
    "d": ("D",),
    "ð": ("DH",),
    "f": ("F",),
    "ɡ": ("G",),
    "g": ("G",),
    "h": ("HH",),
    "k": ("K",),
    "l": ("L",),
    "ɫ": ("L",),
    "m": ("M",),
    "n": ("N",),
    "ŋ": ("NG",),
    "p": ("P",),
    "ɹ": ("R",),
    "r": ("R",),
    "ɾ": ("T",),
    "s": ("S",),
    "ʃ": ("SH",),
    "t": ("T",),
    "θ": ("TH",),
    "v": ("V",),
    "w": ("W",),
    "ʍ": ("W",),
    "j": ("Y",),
    "z": ("Z",),
    "ʒ": ("ZH",),
    "ʔ": ("T",),
    "x": ("K",),
    "ç": ("HH",),
}
_MAX_KEY = max(len(k) for k in IPA_TO_CMU)
_IGNORED = set("ˈˌːˑ_-. ")


def cmudict_path() -> Path:
    """The CMU pronunciation dictionary shipped in the pocketsphinx wheel."""
    import pocketsphinx

    return Path(pocketsphinx.get_model_path()) / "en-us" / "cmudict-en-us.dict"


def load_dictionary(path: str | Path | None = None) -> dict[str, list[Pronunciation]]:
    """Read a Sphinx dictionary (``word PH PH ...``, variants as ``word(2)``).

    Returns word -> list of pronunciations (the first is the main one).
    """
    path = cmudict_path() if path is None else Path(path)
    out: dict[str, list[Pronunciation]] = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            parts = line.split()
            if len(parts) < 2:
                continue
            word = parts[0]
            if word.endswith(")") and "(" in word:
                word = word[: word.index("(")]
            out.setdefault(word, []).append(tuple(parts[1:]))
    return out


def write_dictionary(path: str | Path, entries: Mapping[str, Iterable[Pronunciation]]) -> None:
    """Write word -> pronunciations as a Sphinx dictionary, sorted, variants as ``word(2)``."""
    with open(path, "w", encoding="utf-8") as f:
        for word in sorted(entries):
            for i, pron in enumerate(entries[word]):
                name = word if i == 0 else f"{word}({i + 1})"
                f.write(f"{name} {' '.join(pron)}\n")


def ipa_to_cmu(ipa: str) -> Pronunciation:
    """Map one word of espeak-ng IPA (e.g. ``"h_ə_l_ˈoʊ"``) to CMU phones (``HH AH L OW``).

    Stress, length and syllabic marks are dropped; unknown symbols raise
    ``PronunciationError`` naming the symbol.
    """
    s = "".join(
        c for c in unicodedata.normalize("NFD", ipa) if c not in _IGNORED and not _combining(c)
    )
    phones: list[str] = []
    i = 0
    while i < len(s):
        for n in range(min(_MAX_KEY, len(s) - i), 0, -1):
            key = s[i : i + n]
            if key in IPA_TO_CMU:
                phones.extend(IPA_TO_CMU[key])
                i += n
                break
        else:
            raise PronunciationError(f"IPA symbol {s[i]!r} in {ipa!r} has no CMU phone")
    if not phones:
        raise PronunciationError(f"IPA string {ipa!r} maps to no phones")
    return tuple(phones)


def _combining(c: str) -> bool:
    return unicodedata.combining(c) != 0


def _espeak(lines: list[str], voice: str) -> list[str]:
    exe = shutil.which("espeak-ng")
    if exe is None:
        raise PronunciationError(
            "espeak-ng is not installed (apt-get install espeak-ng); it generates "
            "pronunciations for words missing from CMUdict"
        )
    proc = subprocess.run(
        [exe, "-q", "-v", voice, "--ipa", "--sep=_"],
        input="\n".join(lines) + "\n",
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise PronunciationError(f"espeak-ng failed ({proc.returncode}): {proc.stderr.strip()}")
    return [ln.strip() for ln in proc.stdout.splitlines() if ln.strip()]


def espeak_pronunciations(
    words: Iterable[str], *, voice: str = "en-us"
) -> dict[str, Pronunciation]:
    """CMU pronunciations from espeak-ng for ``words`` (one espeak call per batch).

    A word that espeak-ng renders as several words (digits, "5th") gets the phones of all
    of them concatenated.
    """
    words = list(dict.fromkeys(words))
    if not words:
        return {}
    out: dict[str, Pronunciation] = {}
    lines = _espeak(words, voice)
    if len(lines) != len(words):  # espeak merged or split lines: ask word by word
        lines = [" ".join(_espeak([w], voice)) for w in words]
    for word, line in zip(words, lines, strict=True):
        if not line:
            raise PronunciationError(f"espeak-ng gave no phonemes for {word!r}")
        out[word] = tuple(p for chunk in line.split() for p in ipa_to_cmu(chunk))
    return out


def build_dictionary(
    words: Iterable[str],
    *,
    base: Mapping[str, list[Pronunciation]] | None = None,
    voice: str = "en-us",
) -> tuple[dict[str, list[Pronunciation]], list[str]]:
    """Pronunciations for every word in ``words``.

    Words found in ``base`` (default: the wheel's CMUdict) keep all their variants; the rest
    are generated with espeak-ng. Returns ``(entries, generated)`` where ``generated`` lists
    the words that got an espeak-ng pronunciation.
    """
    base = load_dictionary() if base is None else base
    vocab = sorted(set(words))
    entries = {w: list(base[w]) for w in vocab if w in base}
    missing = [w for w in vocab if w not in base]
    for w, pron in espeak_pronunciations(missing, voice=voice).items():
        entries[w] = [pron]
    return entries, missing
