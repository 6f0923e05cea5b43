"""A small English grammar over the SynthSign lexicon, with an English -> gloss mapping.

Each template builds the English sentence and its gloss together, so the mapping is exact:

* function words (articles, copulas, auxiliaries ``do/will/did``, ``to``, ``at``, ``on``,
  ``in``) are dropped; inflected forms are glossed by their lemma (``likes`` -> LIKE,
  ``children`` -> CHILD, ``him`` -> HE);
* time expressions move to the front of the gloss (time-topic ordering);
* an object noun phrase with an adjective is topicalised (``my sister likes the red apple``
  -> APPLE RED MY SISTER LIKE); adjectives follow their noun, numbers and quantifiers follow
  the plural noun (``three dogs`` -> DOG THREE);
* wh-words go to the end (``where is your book`` -> YOUR BOOK WHERE), negation ``not`` after
  the verb phrase; wh-questions, yes/no questions and negations carry a non-manual marker.

Names are glossed as ``fs-NAME`` and fingerspelled. Gloss tokens are lexicon entries; the
uppercase gloss string is :func:`gloss_string`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robostar_data.synth import lexicon as lx


@dataclass
class Sentence:
    """One sentence with its ground truth.

    Attributes:
        words: English tokens (lowercase, no punctuation).
        gloss: gloss tokens: lexicon entries or ``fs-<name>`` for fingerspelling.
        marker: sentence non-manual: "" (none), "wh", "yn" or "neg".
        neg_index: gloss index of NOT for "neg" sentences (else -1).
    """

    words: list[str]
    gloss: list[str]
    marker: str = ""
    neg_index: int = -1
    template: str = field(default="", compare=False)

    @property
    def text(self) -> str:
        """The English sentence (first letter upper-case, names capitalised, final mark)."""
        toks = [w.capitalize() if w in lx.NAMES else w for w in self.words]
        s = " ".join(toks)
        s = s[:1].upper() + s[1:]
        return s + ("?" if self.marker in ("wh", "yn") else ".")


def gloss_string(gloss: list[str]) -> str:
    """Upper-case gloss line, e.g. ``TOMORROW WE GO SCHOOL``."""
    return " ".join(g.upper() for g in gloss)


# word groups the templates draw from (restricted to the allowed pool); the verb groups are
# template anchors and are never held out as out-of-vocabulary words (see corpus.py)
_EXTRA_OBJECTS = (
    "music", "art", "weather", "news", "job", "color", "word", "moon", "sun", "star", "rain",
    "snow", "world", "life", "time", "vacation", "number", "sentence", "english",
)  # fmt: skip
_FUTURE_TIMES = ("tomorrow", "later", "soon", "today")
_DAYS = (
    "monday", "tuesday", "wednesday", "thursday", "friday", "saturday", "sunday", "weekend",
    "birthday", "holiday",
)  # fmt: skip
_PERIODS = ("morning", "afternoon", "evening", "night", "day", "week", "month", "year")
_SEASONS = ("summer", "winter", "spring", "fall_season")
_FREQUENCY = ("always", "often", "sometimes", "never")
_MOTION_VERBS = ("go", "come", "travel", "drive", "walk", "run", "fly", "move")
_PLACE_VERBS = (
    "work", "sleep", "stay", "wait", "live", "rest", "dance", "sing", "play", "exercise", "shop",
)  # fmt: skip
_THING_ONLY_ADJECTIVES = ("delicious", "expensive", "cheap", "empty", "full", "sour", "wet", "dry")


@dataclass
class _NP:
    en: list[str]
    gl: list[str]
    third_singular: bool
    has_adj: bool = False


class Grammar:
    """Random sentence generator over a word pool (words excluded from the pool never appear).

    Args:
        rng: numpy Generator driving every choice.
        allowed: lexicon words that may appear (None = all).
        names: person names that may appear (fingerspelled).
    """

    def __init__(
        self,
        rng: np.random.Generator,
        *,
        allowed: set[str] | None = None,
        names: tuple[str, ...] = lx.NAMES,
    ) -> None:
        self.rng = rng
        ok = (lambda w: True) if allowed is None else (lambda w: w in allowed)
        self.pool = {k: [w for w in v if ok(w)] for k, v in lx.CATEGORIES.items()}
        self.things = self.pool["object"] + self.pool["food"] + self.pool["animal"]
        self.names = list(names)
        self.ok = ok
        keep = self._keep
        self.extra_objects = keep(_EXTRA_OBJECTS)
        self.future_times = keep(_FUTURE_TIMES)
        self.days = keep(_DAYS)
        self.periods = keep(_PERIODS)
        self.seasons = keep(_SEASONS)
        self.freq = keep(_FREQUENCY)
        self.motion_verbs = keep(_MOTION_VERBS)
        self.place_verbs = keep(_PLACE_VERBS)
        self.person_adj = [w for w in self.pool["adjective"] if w not in _THING_ONLY_ADJECTIVES]
        self.person_adj += keep(("deaf", "hearing"))
        self.templates = [
            ("svo", self._svo, 5.0),
            ("sv", self._sv, 2.0),
            ("motion", self._motion, 2.0),
            ("at_place", self._at_place, 1.5),
            ("wh", self._wh, 2.5),
            ("yn", self._yn, 2.0),
            ("neg", self._neg, 2.0),
            ("describe", self._describe, 2.0),
            ("name", self._name, 1.0),
            ("have", self._have, 1.5),
            ("like_to", self._like_to, 1.5),
            ("compound", self._compound, 4.0),
            ("discourse", self._discourse, 1.5),
        ]

    # --- small helpers -------------------------------------------------------------------
    def _keep(self, words: tuple[str, ...]) -> list[str]:
        return [w for w in words if self.ok(w)]

    def _pick(self, items: list[str]) -> str:
        if not items:
            raise LookupError("empty word pool")
        return items[int(self.rng.integers(len(items)))]

    def _p(self, prob: float) -> bool:
        return bool(self.rng.random() < prob)

    def _subject(self, *, allow_name: bool = True) -> _NP:
        r = self.rng.random()
        if r < 0.4 and self.pool["pronoun"]:
            p = self._pick(self.pool["pronoun"])
            return _NP([p], [p], p in ("he", "she"))
        if r < 0.5 and allow_name and self.names:
            n = self._pick(self.names)
            return _NP([n], [f"fs-{n}"], True)
        return self._person_np()

    def _person_np(self) -> _NP:
        noun = self._pick(self.pool["person"])
        if self._p(0.6) and self.pool["possessive"]:
            pos = self._pick(self.pool["possessive"])
            return _NP([pos, noun], [pos, noun], True)
        if self._p(0.3):
            adj = self._pick(self.person_adj)
            return _NP(["the", lx.surface(adj), noun], [noun, adj], True, True)
        return _NP(["the", noun], [noun], True)

    def _object_np(self, *, allow_adj: bool = True) -> _NP:
        r = self.rng.random()
        if r < 0.12 and self.extra_objects:
            w = self._pick(self.extra_objects)
            return _NP([w], [w], True)
        if r < 0.17 and self.ok("sign") and self.ok("language"):
            return _NP(["sign", "language"], ["sign", "language"], True)
        if r < 0.27 and self.pool["pronoun"]:
            p = self._pick(self.pool["pronoun"])
            return _NP([lx.OBJECT_FORMS[p]], [p], False)
        noun = self._pick(self.things)
        if allow_adj and self._p(0.3):
            adj = self._pick(self.pool["adjective"])
            return _NP(["the", lx.surface(adj), noun], [noun, adj], True, True)
        if self._p(0.2) and self.pool["possessive"]:
            pos = self._pick(self.pool["possessive"])
            return _NP([pos, noun], [pos, noun], True)
        if self._p(0.12) and self.pool["number"]:
            q = self._pick(self.pool["number"][1:])  # two.. (not "one")
            return _NP([lx.surface(q), lx.plural(noun)], [noun, q], False)
        return _NP(["the", noun], [noun], True)

    def _verb(self, verb: str, subj: _NP) -> str:
        return lx.third_person(verb) if subj.third_singular else verb

    def _be(self, subj: _NP) -> str:
        if subj.en == ["i"]:
            return "am"
        return "is" if subj.third_singular else "are"

    def _time(self) -> tuple[list[str], list[str], str]:
        """(english, gloss, tense) with tense "future" or "present" (or none)."""
        r = self.rng.random()
        if r < 0.3 and self.future_times:
            t = self._pick(self.future_times)
            return [t], [t], "future"
        if r < 0.45 and self.days:
            d = self._pick(self.days)
            en = ["on", "my", d] if d in ("birthday", "holiday") else ["on", d]
            gl = ["my", d] if d in ("birthday", "holiday") and self.ok("my") else [d]
            return en, gl, "future"
        if r < 0.6 and self.periods and self.ok("every"):
            p = self._pick(self.periods)
            return ["every", p], ["every", p], "present"
        if r < 0.7 and self.seasons:
            s = self._pick(self.seasons)
            return ["in", "the", lx.surface(s)], [s], "present"
        return [], [], "present"

    # --- templates -----------------------------------------------------------------------
    def _svo(self) -> Sentence:
        subj = self._subject()
        verb = self._pick(self.pool["verb_t"])
        obj = self._object_np()
        ten, tgl, tense = self._time()
        adv = []
        if tense == "present" and not ten and self._p(0.3) and self.freq:
            adv = [self._pick(self.freq)]
        elif self._p(0.12):
            adv = [w for w in [self._pick(["also", "only", "maybe", "really"])] if self.ok(w)]
        vp = ["will", verb] if tense == "future" else [self._verb(verb, subj)]
        tail = []
        if self._p(0.12) and self.ok("again"):
            tail = ["again"]
        en = subj.en + adv + vp + obj.en + tail
        if ten:
            en = ten + en if self._p(0.5) else en + ten
        if obj.has_adj:  # topic-comment
            gl = tgl + obj.gl + subj.gl + adv + [verb] + tail
        else:
            gl = tgl + subj.gl + adv + [verb] + obj.gl + tail
        return Sentence(en, gl)

    def _sv(self) -> Sentence:
        subj = self._subject()
        verb = self._pick(self.pool["verb_i"])
        ten, tgl, tense = self._time()
        vp = ["will", verb] if tense == "future" else [self._verb(verb, subj)]
        adv = []
        if self._p(0.4):
            adv = [
                self._pick(
                    [w for w in ("together", "alone", "well", "again") if self.ok(w)] or ["well"]
                )
            ]
        adv = [a for a in adv if self.ok(a)]
        extra = []
        if self._p(0.3) and self.ok("with"):
            extra_np = self._person_np()
            extra = ["with", *extra_np.en]
            extra_gl = ["with", *extra_np.gl]
        else:
            extra_gl = []
        en = ten + subj.en + vp + adv + extra
        gl = tgl + subj.gl + [verb] + adv + extra_gl
        return Sentence(en, gl)

    def _motion(self) -> Sentence:
        subj = self._subject()
        verb = self._pick(self.motion_verbs)
        place = self._pick(self.pool["place"])
        ten, tgl, tense = self._time()
        vp = ["will", verb] if tense == "future" else [self._verb(verb, subj)]
        dest = ["home"] if place == "home" else ["to", "the", place]
        en = subj.en + vp + dest + ten
        gl = tgl + subj.gl + [verb, place]
        if self._p(0.25) and self.ok("with"):
            comp = self._person_np()
            en = [*en[: len(en) - len(ten)], "with", *comp.en, *ten]
            gl = [*gl, "with", *comp.gl]
        return Sentence(en, gl)

    def _at_place(self) -> Sentence:
        subj = self._subject()
        verb = self._pick(self.place_verbs)
        place = self._pick([p for p in self.pool["place"] if p != "home"])
        ten, tgl, tense = self._time()
        vp = ["will", verb] if tense == "future" else [self._verb(verb, subj)]
        en = subj.en + vp + ["at", "the", place] + ten
        gl = [*tgl, place, *subj.gl, verb]  # location as topic
        return Sentence(en, gl)

    def _wh(self) -> Sentence:
        kind = self._pick(
            [w for w in ("where", "what", "who", "why", "when", "how", "which") if self.ok(w)]
        )
        if kind == "where":
            obj = self._object_np(allow_adj=False)
            if obj.en[0] not in ("the", "my", "your", "his", "her", "our", "their"):
                obj = _NP(["the", *obj.en[-1:]], obj.gl[:1], True)
            en = ["where", "is" if obj.third_singular else "are", *obj.en]
            gl = [*obj.gl, "where"]
        elif kind == "what":
            subj = self._subject()
            verb = self._pick(self.pool["verb_t"])
            en = ["what", "does" if subj.third_singular else "do", *subj.en, verb]
            gl = [*subj.gl, verb, "what"]
        elif kind == "who":
            verb = self._pick(self.pool["verb_t"])
            obj = self._object_np()
            en = ["who", lx.third_person(verb), *obj.en]
            gl = [*obj.gl, verb, "who"]
        elif kind == "why":
            subj = self._subject()
            adj = self._pick(self.person_adj)
            be = self._be(subj)
            en = ["why", be, *subj.en, lx.surface(adj)]
            gl = [*subj.gl, adj, "why"]
        elif kind == "when":
            subj = self._subject()
            verb = self._pick(self.pool["verb_i"])
            en = ["when", "will", *subj.en, verb]
            gl = [*subj.gl, verb, "when"]
        elif kind == "how":
            subj = self._person_np()
            en = ["how", "is", *subj.en]
            gl = [*subj.gl, "how"]
        else:  # which
            noun = self._pick(self.things)
            subj = self._subject(allow_name=False)
            verb = self._pick(self.pool["verb_t"])
            en = ["which", noun, "does" if subj.third_singular else "do", *subj.en, verb]
            gl = [*subj.gl, verb, noun, "which"]
        return Sentence(en, gl, marker="wh")

    def _yn(self) -> Sentence:
        if self._p(0.5):
            subj = self._subject()
            verb = self._pick(self.pool["verb_t"])
            obj = self._object_np(allow_adj=False)
            en = ["does" if subj.third_singular else "do", *subj.en, verb, *obj.en]
            gl = [*subj.gl, verb, *obj.gl]
            if self._p(0.3) and self.ok("or"):
                other = self._pick(self.things)
                en += ["or", "the", other]
                gl += ["or", other]
        else:
            subj = self._subject()
            adj = self._pick(self.person_adj)
            be = {"am": "am", "is": "is", "are": "are"}[self._be(subj)]
            en = [be, *subj.en, lx.surface(adj)]
            if self._p(0.5) and self.ok("today"):
                en.append("today")
                gl = ["today", *subj.gl, adj]
            else:
                gl = [*subj.gl, adj]
        return Sentence(en, gl, marker="yn")

    def _neg(self) -> Sentence:
        subj = self._subject()
        if self._p(0.6):
            verb = self._pick(self.pool["verb_t"])
            obj = self._object_np(allow_adj=False)
            past = self._p(0.3) and self.ok("yesterday")
            aux = "did" if past else ("does" if subj.third_singular else "do")
            en = ([] if not past else ["yesterday"]) + [*subj.en, aux, "not", verb, *obj.en]
            gl = (["yesterday"] if past else []) + [*subj.gl, verb, *obj.gl, "not"]
        else:
            adj = self._pick(self.person_adj)
            en = [*subj.en, self._be(subj), "not", lx.surface(adj)]
            if self._p(0.4) and self.ok("now"):
                en.append("now")
                gl = ["now", *subj.gl, adj, "not"]
            else:
                gl = [*subj.gl, adj, "not"]
        return Sentence(en, gl, marker="neg", neg_index=len(gl) - 1)

    def _describe(self) -> Sentence:
        r = self.rng.random()
        if r < 0.4:
            noun = self._pick(self.things)
            det = self._pick([w for w in ("this", "that") if self.ok(w)] or ["the"])
            adj = self._pick(self.pool["adjective"])
            very = ["very"] if self._p(0.35) and self.ok("very") else []
            en = [det, noun, "is", *very, lx.surface(adj)]
            gl = ([det] if det != "the" else []) + [noun, *very, adj]
        elif r < 0.7:
            subj = self._subject()
            adj = self._pick(self.person_adj)
            really = ["really"] if self._p(0.3) and self.ok("really") else []
            ten = []
            tgl = []
            if self._p(0.4) and self.ok("yesterday"):
                ten, tgl = ["yesterday"], ["yesterday"]
                be = "was" if subj.third_singular or subj.en == ["i"] else "were"
            else:
                be = self._be(subj)
            en = [*ten, *subj.en, be, *really, lx.surface(adj)]
            gl = [*tgl, *subj.gl, *really, adj]
        else:
            noun = self._pick(self.things)
            where = self._pick([w for w in ("here", "there") if self.ok(w)] or ["here"])
            pos = self._pick(self.pool["possessive"]) if self.pool["possessive"] else "the"
            en = [pos, noun, "is", where]
            gl = ([pos] if pos != "the" else []) + [noun, where]
        return Sentence(en, gl)

    def _name(self) -> Sentence:
        n = self._pick(self.names)
        r = self.rng.random()
        if r < 0.4:
            en = ["my", "name", "is", n]
            gl = ["my", "name", f"fs-{n}"]
            if self._p(0.4) and self.ok("hello"):
                en, gl = ["hello", *en], ["hello", *gl]
        elif r < 0.7:
            person = self._pick(self.pool["person"])
            pos = self._pick(self.pool["possessive"])
            verb = self._pick(self.pool["verb_t"])
            obj = self._object_np(allow_adj=False)
            en = [pos, person, n, lx.third_person(verb), *obj.en]
            gl = [pos, person, f"fs-{n}", verb, *obj.gl]
        else:
            person = self._pick(self.pool["person"])
            en = ["this", "is", "my", person, n]
            gl = ["this", "my", person, f"fs-{n}"]
        return Sentence(en, gl)

    def _have(self) -> Sentence:
        subj = self._subject()
        noun = self._pick(self.things)
        q = self._pick([w for w in self.pool["number"] if w != "one"])
        en = [*subj.en, self._verb("have", subj), lx.surface(q), lx.plural(noun)]
        gl = [*subj.gl, "have", noun, q]
        if self._p(0.3) and self.ok("at") is not None:
            place = self._pick(self.pool["place"])
            en += ["at", "home"] if place == "home" else ["at", "the", place]
            gl = [place, *gl]
        return Sentence(en, gl)

    def _like_to(self) -> Sentence:
        subj = self._subject()
        lead = self._pick(
            [w for w in ("like", "want", "need", "love", "hate", "prefer") if self.ok(w)]
        )
        verb = self._pick(self.pool["verb_i"])
        ten, tgl, tense = self._time()
        adv = (
            [self._pick(self.freq)]
            if tense == "present" and not ten and self._p(0.3) and self.freq
            else []
        )
        en = subj.en + adv + [self._verb(lead, subj), "to", verb] + ten
        gl = tgl + subj.gl + adv + [lead, verb]
        return Sentence(en, gl)

    def _compound(self) -> Sentence:
        first = self._pick_simple()
        second = self._pick_simple()
        conj = self._pick([w for w in ("and", "but", "because") if self.ok(w)])
        return Sentence([*first.words, conj, *second.words], [*first.gloss, conj, *second.gloss])

    def _pick_simple(self) -> Sentence:
        f = self._pick(["svo", "sv", "motion", "describe", "like_to"])
        return {
            "svo": self._svo,
            "sv": self._sv,
            "motion": self._motion,
            "describe": self._describe,
            "like_to": self._like_to,
        }[f]()

    def _discourse(self) -> Sentence:
        r = self.rng.random()
        if r < 0.3:
            verb = self._pick(self.pool["verb_t"])
            obj = self._object_np(allow_adj=False)
            return Sentence(["please", verb, *obj.en], ["please", verb, *obj.gl])
        if r < 0.5:
            place = self._pick(self.pool["place"])
            return Sentence(
                ["welcome", "to", "the", place, "my", "friend"], ["welcome", place, "my", "friend"]
            )
        if r < 0.7:
            base = self._svo()
            lead = self._pick([w for w in ("yes", "no", "sorry", "hello", "goodbye") if self.ok(w)])
            return Sentence([lead, *base.words], [lead, *base.gloss])
        t = self._pick([*self.future_times, "later"])
        return Sentence(["thank", "you", "see", "you", t], ["thank", "you", "see", "you", t])

    def sample(self, *, min_words: int = 4, max_words: int = 20, max_tries: int = 200) -> Sentence:
        """One random sentence of ``min_words``-``max_words`` English words."""
        weights = np.array([w for _, _, w in self.templates])
        weights = weights / weights.sum()
        for _ in range(max_tries):
            name, fn, _w = self.templates[int(self.rng.choice(len(self.templates), p=weights))]
            try:
                s = fn()
            except LookupError:
                continue
            if min_words <= len(s.words) <= max_words and all(self._gloss_ok(g) for g in s.gloss):
                s.template = name
                return s
        raise LookupError("could not sample a sentence from this word pool")

    def _gloss_ok(self, g: str) -> bool:
        return g.startswith("fs-") or self.ok(g)
