"""Lexical sign retrieval (appendix A.2, following SOKE).

A dictionary maps words to isolated-sign instances. For each word the instance with the
lowest tokenizer reconstruction MAE is its *prototype*; its body / left / right FSQ codes are
normalised to 10 tokens per part by zero-order index resampling (position t takes code
floor(t L / 10), which shrinks and stretches alike). Retrieval is lookup, not embedding search:

1. the sentence is split on whitespace; each word becomes its uppercase alphanumeric form
   (``"don't," -> "DONT"``);
2. a word missing from the dictionary falls back to its lemma: an irregular English form first
   (:data:`IRREGULAR_FORMS`: ``HAS -> HAVE``, ``HIM -> HE``, ``CHILDREN -> CHILD``,
   ``WENT -> GO``, ...), then suffix lemmas (``-IES -> -Y``, ``-ING``, ``-ED``, ``-ES``, ``-S``,
   doubled final consonants, ...), first hit wins;
3. matches are kept in sentence order, duplicates removed, the first K = 3 kept.

The cues are serialised into the text prompt (``serialise``); in training they are dropped per
sample with p = 0.10, never at validation or inference.

Fingerspelling cues (an addition to the paper, switchable with ``fingerspell``): names are
fingerspelled in ASL, and a name the dictionary does not know is otherwise only a few word
pieces to the text encoder. A capitalised alphabetic word without a dictionary match (the
sentence-initial word only when it is not a common function word) is serialised letter by
letter (``"SPELL Q U I N N"``), at most ``max_spelled`` per sentence, after the prototypes.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robostar_core.text import normalize_word
from robostar_generator.model.config import PARTS
from robostar_generator.model.exceptions import TokenRangeError

# (suffix, replacement) tried in order for the lemma fallback; uppercase forms.
SUFFIX_RULES: tuple[tuple[str, str], ...] = (
    ("IES", "Y"),
    ("IED", "Y"),
    ("ING", ""),
    ("ING", "E"),
    ("ED", ""),
    ("ED", "E"),
    ("ES", ""),
    ("S", ""),
    ("ER", ""),
    ("EST", ""),
    ("LY", ""),
)
IRREGULAR_FORMS: dict[str, str] = {
    # object pronouns (glossed as the subject pronoun's sign)
    "ME": "I", "HIM": "HE", "US": "WE", "THEM": "THEY",
    # irregular present third person
    "HAS": "HAVE", "DOES": "DO", "GOES": "GO",
    # irregular plurals
    "CHILDREN": "CHILD", "MEN": "MAN", "WOMEN": "WOMAN", "PEOPLE": "PERSON", "MICE": "MOUSE",
    "KNIVES": "KNIFE", "WIVES": "WIFE", "FEET": "FOOT", "TEETH": "TOOTH", "GEESE": "GOOSE",
    # irregular past tense and past participle
    "HAD": "HAVE", "DID": "DO", "DONE": "DO", "WENT": "GO", "GONE": "GO", "CAME": "COME",
    "SAW": "SEE", "SEEN": "SEE", "BOUGHT": "BUY", "ATE": "EAT", "EATEN": "EAT",
    "DRANK": "DRINK", "DRUNK": "DRINK", "WROTE": "WRITE", "WRITTEN": "WRITE", "MADE": "MAKE",
    "FOUND": "FIND", "LOST": "LOSE", "BROUGHT": "BRING", "TOOK": "TAKE", "TAKEN": "TAKE",
    "GAVE": "GIVE", "GIVEN": "GIVE", "KNEW": "KNOW", "KNOWN": "KNOW",
    "UNDERSTOOD": "UNDERSTAND", "FORGOT": "FORGET", "FORGOTTEN": "FORGET", "TAUGHT": "TEACH",
    "MET": "MEET", "DREW": "DRAW", "DRAWN": "DRAW", "BUILT": "BUILD", "BROKE": "BREAK",
    "BROKEN": "BREAK", "SENT": "SEND", "THREW": "THROW", "THROWN": "THROW", "CAUGHT": "CATCH",
    "HELD": "HOLD", "CHOSE": "CHOOSE", "CHOSEN": "CHOOSE", "PAID": "PAY", "KEPT": "KEEP",
    "TOLD": "TELL", "HEARD": "HEAR", "FELT": "FEEL", "HID": "HIDE", "HIDDEN": "HIDE",
    "WORE": "WEAR", "WORN": "WEAR", "SLEPT": "SLEEP", "RAN": "RUN", "SWAM": "SWIM",
    "SWUM": "SWIM", "SANG": "SING", "SUNG": "SING", "SAT": "SIT", "STOOD": "STAND",
    "DROVE": "DRIVE", "DRIVEN": "DRIVE", "FLEW": "FLY", "FLOWN": "FLY", "FELL": "FALL",
    "FALLEN": "FALL", "LEFT": "LEAVE", "WON": "WIN", "THOUGHT": "THINK", "SOLD": "SELL",
    "BEGAN": "BEGIN", "BEGUN": "BEGIN", "SAID": "SAY", "SPOKE": "SPEAK", "SPOKEN": "SPEAK",
}  # fmt: skip
"""Irregular English forms and their lemma (uppercase), tried before the suffix rules. Only
used when the dictionary lacks the form itself (a dictionary with a sign for ``LEFT`` or
``SAW`` keeps it)."""
SEPARATOR = " [SIGNS]"
MAX_NATIVE_TOKENS = 32  # cap of a native-length prototype [finest tokens] (4 frames each)
SPELL_TAG = "SPELL"
# sentence-initial capitalised words that are not names
FUNCTION_WORDS = frozenset(
    {
        "THE",
        "A",
        "AN",
        "IN",
        "ON",
        "AT",
        "TO",
        "OF",
        "FOR",
        "WITH",
        "AND",
        "BUT",
        "OR",
        "IF",
        "WHEN",
        "EVERY",
        "THIS",
        "THAT",
        "THESE",
        "THOSE",
    }
)


def lemma_candidates(word: str) -> list[str]:
    """Lemma candidates of a normalised word, most specific first: its irregular lemma
    (:data:`IRREGULAR_FORMS`), then the suffix-stripped forms.

    A doubled final consonant left by stripping (``RUNNING -> RUNN``) also yields the
    single-consonant form (``RUN``). Suffix candidates shorter than 2 characters are skipped.
    """
    out: list[str] = [IRREGULAR_FORMS[word]] if word in IRREGULAR_FORMS else []
    for suffix, repl in SUFFIX_RULES:
        if word.endswith(suffix) and len(word) > len(suffix) + 1:
            stem = word[: -len(suffix)] + repl
            if len(stem) >= 2:
                out.append(stem)
            if not repl and len(stem) >= 3 and stem[-1] == stem[-2] and stem[-1] not in "AEIOU":
                out.append(stem[:-1])
    return list(dict.fromkeys(out))


def resample_codes(codes: np.ndarray, n: int) -> np.ndarray:
    """Zero-order index resampling of a (L,) code sequence to (n,): out[t] = codes[floor(tL/n)]."""
    codes = np.asarray(codes)
    if codes.ndim != 1 or codes.size == 0:
        raise TokenRangeError(f"prototype codes must be a non-empty (L,) array, got {codes.shape}")
    idx = (np.arange(n) * codes.size) // n
    return codes[idx].astype(np.int64)


@dataclass(frozen=True)
class RetrievedSign:
    """One retrieved dictionary entry: the matched word and its prototype {part: (10,)}.

    A fingerspelling cue has ``spelled=True`` and no tokens.
    """

    word: str
    tokens: dict[str, np.ndarray]
    spelled: bool = False


class SignRetriever:
    """Dictionary lookup of sign prototypes and their serialisation into the prompt.

    Args:
        prototypes: {normalised word: {part: code sequence}}; each sequence is resampled to
            ``tokens_per_part`` codes.
        top_k: K, the most prototypes per sentence (paper: 3).
        tokens_per_part: codes per part and prototype (paper: 10); 0 keeps each prototype's own
            length (at most :data:`MAX_NATIVE_TOKENS`), so a cue also says how long its sign is.
        fingerspell: add fingerspelling cues for unmatched capitalised words (names).
        max_spelled: the most fingerspelled words per sentence.
    """

    def __init__(
        self,
        prototypes: Mapping[str, Mapping[str, Sequence[int] | np.ndarray]],
        *,
        top_k: int = 3,
        tokens_per_part: int = 10,
        fingerspell: bool = True,
        max_spelled: int = 3,
    ) -> None:
        self.fingerspell = bool(fingerspell)
        self.max_spelled = int(max_spelled)
        self.top_k = int(top_k)
        self.tokens_per_part = int(tokens_per_part)
        self.prototypes: dict[str, dict[str, np.ndarray]] = {}
        for word, parts in prototypes.items():
            key = normalize_word(word)
            missing = [p for p in PARTS if p not in parts]
            if missing or not key:
                raise TokenRangeError(f"prototype {word!r} lacks parts {missing} or is empty")
            n = self.tokens_per_part or min(len(np.asarray(parts[PARTS[0]])), MAX_NATIVE_TOKENS)
            self.prototypes[key] = {p: resample_codes(np.asarray(parts[p]), n) for p in PARTS}

    def __len__(self) -> int:
        return len(self.prototypes)

    def lookup(self, word: str) -> str | None:
        """Dictionary key for one raw word (exact form, then lemma fallback) or ``None``."""
        w = normalize_word(word)
        if not w:
            return None
        if w in self.prototypes:
            return w
        return next((c for c in lemma_candidates(w) if c in self.prototypes), None)

    def match(self, text: str) -> list[str]:
        """Matched dictionary keys in sentence order, deduplicated, at most ``top_k``."""
        out: list[str] = []
        for word in text.split():
            key = self.lookup(word)
            if key is not None and key not in out:
                out.append(key)
                if len(out) == self.top_k:
                    break
        return out

    def spelled(self, text: str) -> list[str]:
        """Unmatched capitalised alphabetic words to fingerspell (see the module docstring)."""
        if not self.fingerspell:
            return []
        out: list[str] = []
        for i, word in enumerate(text.split()):
            w = normalize_word(word)
            core = word.strip(".,;:!?\"'()")
            if not w.isalpha() or not core[:1].isupper() or self.lookup(word) is not None:
                continue
            if (i == 0 and w in FUNCTION_WORDS) or w in out:
                continue
            out.append(w)
            if len(out) == self.max_spelled:
                break
        return out

    def retrieve(self, text: str) -> list[RetrievedSign]:
        """The prototypes of :meth:`match`, then the fingerspelling cues of :meth:`spelled`."""
        signs = [RetrievedSign(k, self.prototypes[k]) for k in self.match(text)]
        return signs + [RetrievedSign(w, {}, spelled=True) for w in self.spelled(text)]

    @staticmethod
    def serialise(signs: Sequence[RetrievedSign]) -> str:
        """Text form of the cues: ``" [SIGNS] HELLO B 3 17 ... L ... R ... | WORLD ..."``."""
        if not signs:
            return ""
        tag = {"body": "B", "left_hand": "L", "right_hand": "R"}
        items = [
            f"{SPELL_TAG} " + " ".join(s.word)
            if s.spelled
            else s.word
            + " "
            + " ".join(f"{tag[p]} " + " ".join(map(str, s.tokens[p])) for p in PARTS)
            for s in signs
        ]
        return SEPARATOR + " " + " | ".join(items)

    def prompt(self, text: str) -> str:
        """The conditioning prompt C_x: the sentence followed by its serialised cues."""
        return text + self.serialise(self.retrieve(text))

    # --- building and persistence ------------------------------------------------------
    @classmethod
    def build(
        cls,
        dictionary: Mapping[str, Sequence[object]],
        encode: Callable[[object], dict[str, np.ndarray]],
        reconstruction_error: Callable[[object], float],
        **kwargs,
    ) -> SignRetriever:
        """Pick each word's prototype: the instance with the lowest reconstruction error.

        Args:
            dictionary: word -> instances (e.g. ``Motion`` clips).
            encode: instance -> finest codes {part: (L,)} (the generator's tokenizer).
            reconstruction_error: instance -> tokenizer reconstruction MAE.
        """
        protos: dict[str, dict[str, np.ndarray]] = {}
        for word, instances in dictionary.items():
            if not instances:
                continue
            errors = [float(reconstruction_error(x)) for x in instances]
            protos[word] = encode(instances[int(np.argmin(errors))])
        return cls(protos, **kwargs)

    def save(self, path: str | Path) -> None:
        """Write the prototypes as JSON."""
        data = {
            "top_k": self.top_k,
            "tokens_per_part": self.tokens_per_part,
            "fingerspell": self.fingerspell,
            "max_spelled": self.max_spelled,
            "prototypes": {
                w: {p: v.tolist() for p, v in d.items()} for w, d in self.prototypes.items()
            },
        }
        Path(path).write_text(json.dumps(data))

    @classmethod
    def load(cls, path: str | Path) -> SignRetriever:
        """Inverse of :meth:`save`."""
        data = json.loads(Path(path).read_text())
        return cls(
            data["prototypes"],
            top_k=data["top_k"],
            tokens_per_part=data["tokens_per_part"],
            fingerspell=data.get("fingerspell", True),
            max_spelled=data.get("max_spelled", 3),
        )


def build_from_motions(
    dictionary: Mapping[str, Sequence],
    tokenizer,
    *,
    trim_fraction: float | None = None,
    **kwargs,
) -> SignRetriever:
    """:meth:`SignRetriever.build` with a motion tokenizer's encode and reconstruction MAE.

    Args:
        dictionary: word -> ``Motion`` instances (``.data`` (T, 133) [rad]).
        tokenizer: the generator's :class:`~robostar_generator.tokenizer.MotionTokenizer`.
        trim_fraction: cut each prototype's leading and trailing rest before encoding it
            (:func:`robostar_core.motion.transition.trim_rest` with this threshold), so its
            10 codes describe the sign rather than the approach from rest (an extension;
            ``None`` encodes the whole clip, as the paper).
    """
    from robostar_core.motion.transition import trim_rest

    def encode(motion) -> dict[str, np.ndarray]:
        data = (
            motion.data
            if trim_fraction is None
            else trim_rest(motion.data, active_fraction=trim_fraction)
        )
        tokens, L = tokenizer.encode(data[None])
        return {p: tokens[p][0, : int(L[0])].cpu().numpy() for p in PARTS}

    def error(motion) -> float:
        tokens, _ = tokenizer.encode(motion.data[None])
        recon = tokenizer.decode(tokens)[0, : len(motion.data)].cpu().numpy()
        return float(np.abs(recon - motion.data).mean())

    return SignRetriever.build(dictionary, encode, error, **kwargs)
