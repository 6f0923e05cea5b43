"""The SynthSign lexicon: English content words by grammatical category, and their forms.

Every word here gets one sign (:mod:`phonology`). Function words (articles, copulas,
auxiliaries, prepositions) appear in the English sentences but are dropped in the gloss.
Names are not in the lexicon: they are fingerspelled (:mod:`fingerspelling`).
"""

from __future__ import annotations

from typing import Final

PRONOUNS: Final = ("i", "you", "he", "she", "we", "they")
POSSESSIVES: Final = {
    "i": "my",
    "you": "your",
    "he": "his",
    "she": "her",
    "we": "our",
    "they": "their",
}
OBJECT_FORMS: Final = {
    "i": "me",
    "you": "you",
    "he": "him",
    "she": "her",
    "we": "us",
    "they": "them",
}

PERSONS: Final = (
    "mother", "father", "sister", "brother", "friend", "teacher", "student", "doctor", "boy",
    "girl", "man", "woman", "baby", "child", "family", "neighbor", "nurse", "police", "farmer",
    "artist", "grandmother", "grandfather", "aunt", "uncle", "cousin", "son", "daughter", "husband",
    "wife", "boss", "worker", "driver", "waiter", "lawyer", "dentist", "pilot", "soldier", "singer",
    "dancer", "writer", "player", "coach", "king", "queen", "person", "parent", "chef", "hearing",
    "interpreter", "engineer",
)  # fmt: skip
ANIMALS: Final = (
    "dog", "cat", "bird", "horse", "cow", "fish", "pig", "sheep", "mouse", "lion", "tiger", "bear",
    "monkey", "elephant", "rabbit", "snake", "duck", "chicken", "frog", "butterfly", "deer", "wolf",
    "giraffe", "turtle", "whale",
)  # fmt: skip
FOODS: Final = (
    "apple", "bread", "water", "coffee", "tea", "milk", "juice", "cake", "cookie", "pizza",
    "soup", "rice", "egg", "cheese", "meat", "banana", "orange", "salad", "sandwich", "candy",
    "chocolate", "butter", "sugar", "salt", "potato", "tomato", "carrot", "corn", "beer", "wine",
    "pie", "noodle", "grape", "lemon", "cereal", "hamburger", "popcorn", "ice", "honey", "peach",
)  # fmt: skip
OBJECTS: Final = (
    "book", "car", "phone", "computer", "table", "chair", "door", "window", "bed", "cup",
    "ball", "shirt", "shoe", "hat", "bag", "key", "pen", "paper", "letter", "picture",
    "camera", "clock", "wallet", "money", "ticket", "bicycle", "bus", "train", "airplane", "boat",
    "box", "gift", "flower", "tree", "guitar", "piano", "television", "movie", "game", "toy",
    "lamp", "umbrella", "glasses", "coat", "dress", "pants", "sock", "glove", "ring", "newspaper",
    "magazine", "map", "bottle", "plate", "spoon", "fork", "knife", "towel", "soap", "brush",
    "medicine", "card", "email", "song", "story", "question", "problem", "idea", "homework", "test",
)  # fmt: skip
PLACES: Final = (
    "school", "home", "house", "store", "park", "hospital", "city", "church", "library",
    "restaurant", "office", "bank", "beach", "farm", "airport", "hotel", "kitchen", "bathroom",
    "garden", "museum", "university", "country", "street", "mountain", "river", "lake", "forest",
    "zoo", "theater", "gym", "class", "party", "meeting", "market", "station", "island",
)  # fmt: skip
TRANSITIVE_VERBS: Final = (
    "like", "want", "need", "see", "buy", "eat", "drink", "read", "write", "make", "find", "have",
    "lose", "bring", "take", "give", "help", "love", "hate", "know", "understand", "remember",
    "forget", "teach", "learn", "watch", "meet", "call", "visit", "sell", "open", "close", "carry",
    "clean", "cook", "draw", "paint", "build", "break", "fix", "wash", "send", "show", "throw",
    "catch", "hold", "use", "borrow", "choose", "pay", "order", "finish", "start", "try", "keep",
    "ask", "tell", "follow", "hear", "feel", "touch", "miss", "enjoy", "prefer", "study",
    "practice", "share", "hide", "wear", "cut", "kick",
)  # fmt: skip
INTRANSITIVE_VERBS: Final = (
    "go", "come", "sleep", "work", "run", "walk", "swim", "dance", "sing", "play", "cry",
    "laugh", "smile", "sit", "stand", "wait", "rest", "travel", "drive", "fly", "jump", "fall",
    "live", "stay", "leave", "arrive", "win", "think", "worry", "hurry", "relax", "exercise",
    "shop", "argue", "agree", "celebrate", "pray", "vote", "graduate", "move",
)  # fmt: skip
ADJECTIVES: Final = (
    "big", "small", "red", "blue", "green", "yellow", "black", "white", "happy", "sad", "angry",
    "tired", "hungry", "thirsty", "hot", "cold", "new", "old", "good", "bad", "beautiful",
    "ugly", "fast", "slow", "easy", "hard", "expensive", "cheap", "clean_adj", "dirty", "tall",
    "short", "long", "young", "smart", "funny", "nice", "strong", "weak", "busy", "sick",
    "healthy", "rich", "poor", "quiet", "loud", "early", "late", "important", "wonderful",
    "boring", "interesting", "delicious", "dangerous", "safe", "famous", "brown", "pink",
    "purple", "gray", "full", "empty", "heavy", "light", "warm", "cool", "wet", "dry", "sweet",
    "sour", "soft", "different", "same", "ready", "free", "excited", "scared", "proud", "bored",
    "sleepy",
)  # fmt: skip
TIME_WORDS: Final = (
    "today", "yesterday", "tomorrow", "now", "morning", "afternoon", "evening", "night",
    "week", "month", "year", "monday", "tuesday", "wednesday", "thursday", "friday", "saturday",
    "sunday", "later", "before", "after", "soon", "summer", "winter", "spring", "fall_season",
    "weekend", "birthday", "holiday", "always", "never", "sometimes", "often", "again",
)  # fmt: skip
ADVERBS: Final = ("very", "really", "not", "also", "only", "maybe", "together", "alone", "well")
WH_WORDS: Final = ("what", "where", "who", "when", "why", "how", "which")
NAMES: Final = (
    "anna", "ben", "carlos", "diana", "emma", "frank", "grace", "hugo", "iris", "jack", "kim",
    "leo", "maria", "nina", "omar", "paul", "rosa", "sam", "tina", "victor", "wendy", "yuki",
    "zoe", "adam", "bella", "chris", "dev", "eli", "fatima", "george", "hana", "ivan", "julia",
    "kofi", "lena", "max", "noor", "oscar", "priya", "quinn",
)  # fmt: skip
"""Person names: not lexicon entries, always fingerspelled."""
NUMBERS: Final = (
    "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "many",
    "some", "all", "few", "hundred",
)  # fmt: skip
MISC: Final = (
    "yes", "no", "please", "thank", "sorry", "hello", "goodbye", "name", "sign", "language",
    "english", "deaf", "welcome", "fine", "because", "but", "and", "or", "if", "with",
    "for", "about", "here", "there", "this", "that", "other", "every", "more", "less",
    "time", "day", "people", "world", "life", "job", "weather", "rain", "snow", "sun", "moon",
    "star", "music", "art", "color", "number", "word", "sentence", "news", "vacation",
)  # fmt: skip

# Category -> words. Entries with a suffix ("clean_adj", "fall_season") disambiguate a
# second sense of an English word; :func:`surface` gives the written form.
CATEGORIES: Final[dict[str, tuple[str, ...]]] = {
    "pronoun": PRONOUNS,
    "possessive": tuple(POSSESSIVES.values()),
    "person": PERSONS,
    "animal": ANIMALS,
    "food": FOODS,
    "object": OBJECTS,
    "place": PLACES,
    "verb_t": TRANSITIVE_VERBS,
    "verb_i": INTRANSITIVE_VERBS,
    "adjective": ADJECTIVES,
    "time": TIME_WORDS,
    "adverb": ADVERBS,
    "wh": WH_WORDS,
    "number": NUMBERS,
    "misc": MISC,
}


def all_words() -> tuple[str, ...]:
    """Every lexicon entry in a fixed order (categories in ``CATEGORIES`` order), unique."""
    seen: dict[str, None] = {}
    for words in CATEGORIES.values():
        for w in words:
            seen.setdefault(w, None)
    return tuple(seen)


def surface(word: str) -> str:
    """The English spelling of a lexicon entry (``clean_adj`` -> ``clean``)."""
    for suffix in ("_adj", "_adv", "_noun", "_season"):
        if word.endswith(suffix):
            return word[: -len(suffix)]
    return word


_IRREGULAR_3SG: Final = {"go": "goes", "do": "does", "have": "has", "be": "is"}
_IRREGULAR_PLURAL: Final = {
    "child": "children", "man": "men", "woman": "women", "person": "people", "fish": "fish",
    "sheep": "sheep", "mouse": "mice", "deer": "deer", "police": "police", "family": "families",
    "glasses": "glasses", "pants": "pants", "knife": "knives", "wife": "wives",
}  # fmt: skip


def third_person(verb: str) -> str:
    """Present 3rd-person singular of a verb lemma (``watch`` -> ``watches``)."""
    if verb in _IRREGULAR_3SG:
        return _IRREGULAR_3SG[verb]
    if verb.endswith(("s", "sh", "ch", "x", "z", "o")):
        return verb + "es"
    if verb.endswith("y") and verb[-2] not in "aeiou":
        return verb[:-1] + "ies"
    return verb + "s"


def plural(noun: str) -> str:
    """English plural of a noun lemma (``baby`` -> ``babies``)."""
    if noun in _IRREGULAR_PLURAL:
        return _IRREGULAR_PLURAL[noun]
    if noun.endswith(("s", "sh", "ch", "x", "z")):
        return noun + "es"
    if noun.endswith("y") and noun[-2] not in "aeiou":
        return noun[:-1] + "ies"
    return noun + "s"
