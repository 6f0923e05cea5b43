"""Fingerspelling through the product path: plan -> token stream -> retarget decode + splice.

The generator is a small untrained model with a sign dictionary, the decoder the real
streaming token decoder of its tokenizer, the service the real RetargetService; only the
per-frame retarget function is a stand-in (the robot hand is checked in
``tests/retarget/test_fingerspelling_robot.py``).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from robostar_core.motion.fingerspelling import (
    LETTERS,
    collapse_doubles,
    letter_accuracy,
    read_letters,
    spelling,
)
from robostar_generator.model import SignGenerator
from robostar_generator.model.retrieval import SignRetriever
from robostar_generator.spelling import plan_spelling, spell_frames
from robostar_generator.token_stream import known_word_test, token_stream
from robostar_retarget.schedule import ReferenceScheduler
from robostar_retarget.service import RetargetService
from tests.models import tiny_generator_checkpoint

WORDS = ("MY", "NAME", "I", "LIKE", "FRIEND", "HELLO")


@pytest.fixture(scope="module")
def generator(tmp_path_factory: pytest.TempPathFactory) -> SignGenerator:
    gen = SignGenerator.load(tiny_generator_checkpoint(tmp_path_factory.mktemp("g") / "gen"))
    codes = {p: np.arange(10) for p in ("body", "left_hand", "right_hand")}
    gen.retriever = SignRetriever({w: codes for w in WORDS})
    return gen


_DICTIONARY = SignRetriever(
    {w: {p: [0] for p in ("body", "left_hand", "right_hand")} for w in WORDS}
)


def _known(word: str) -> bool:
    return _DICTIONARY.lookup(word) is not None


def test_plan_spells_unknown_words_whatever_their_case() -> None:
    plan = plan_spelling("My name is Zoe and I like hippopotamus!", _known)
    assert plan.text == "My name is and I like"
    assert [w for w, _ in plan.words] == ["Zoe", "hippopotamus"]
    # after 2 of the 4 signed words (MY NAME | I LIKE), then after all of them
    assert [s for _, s in plan.words] == [pytest.approx(2 / 4), 1.0]
    assert plan_spelling("my friends", _known).words == ()  # lemma fallback: FRIEND
    assert plan_spelling("hello 42", _known).words == (("42", 1.0),)
    assert plan_spelling("the of", _known).words == ()  # function words are not spelled
    assert spell_frames(plan, 100, fps=24.0) == (("Zoe", 50), ("hippopotamus", 93))
    # noise is bounded: at most 8 words spelled, nothing longer than 64 characters
    noise = plan_spelling("hello " + " ".join(f"w{i}x" for i in range(20)) + " " + "a" * 70, _known)
    assert [w for w, _ in noise.words] == [f"w{i}x" for i in range(8)]
    assert noise.text == "hello"
    # punctuation and other scripts are nothing to sign; accents are spelled without them
    assert plan_spelling("Bob ?", _known) == plan_spelling("Bob", _known)
    assert plan_spelling("Bob — Alice!", _known).text == ""
    assert plan_spelling("my name ß 東京", _known).words == (("ß", 1.0),)
    assert plan_spelling("hello " + "7" * 20, _known).words == ()  # 100 letters: noise


def _service(decoded: list, decoder_factory) -> RetargetService:
    svc = RetargetService(
        retarget=lambda motion, first: motion.data[:, :2].astype(np.float64),
        decoder_factory=decoder_factory,
        scheduler=ReferenceScheduler(24.0, lead=0.0, gap=0.0, max_frames=100_000),
        on_event=lambda *e: None,
        on_decoded=decoded.append,
    )
    svc.start()
    return svc


def _wait(svc: RetargetService, decoded: list, n: int, timeout: float = 60.0) -> None:
    t_end = time.monotonic() + timeout
    while len(decoded) < n and time.monotonic() < t_end:
        svc.tick()
        time.sleep(0.005)


def test_tokens_carry_the_plan_and_the_decoded_motion_spells_fifty_random_words(
    generator: SignGenerator,
) -> None:
    from robostar_generator.tokenizer import StreamingDecoder

    known = known_word_test(generator)
    assert known is not None and known("likes") and not known("Zoe")
    rng = np.random.default_rng(0)
    words = ["".join(rng.choice(list(LETTERS), size=int(rng.integers(3, 9)))) for _ in range(50)]
    decoded: list = []
    svc = _service(decoded, lambda: StreamingDecoder(generator.tokenizer))
    lengths = []
    try:
        for i, word in enumerate(words):
            text = f"my name {word.lower()} I like"
            chunks = list(token_stream(generator, text, known=known, chunk_tokens=3))
            assert all(c.spelled == chunks[0].spelled for c in chunks)
            ((w, frame),) = chunks[0].spelled
            n = chunks[0].finest_length * 4  # halfway: after MY NAME, before I LIKE
            assert w == word.lower() and abs(frame - n / 2) <= 1
            lengths.append(chunks[-1].finest_length * 4)
            for c in chunks:
                c.utterance_id = f"u{i}"
                svc.submit_tokens(c)
        _wait(svc, decoded, len(words))
    finally:
        svc.stop()
    assert len(decoded) == len(words)
    scores = []
    for word, d, n in zip(words, decoded, lengths, strict=True):
        ((w, start, stop),) = d.spelled
        assert w == word.lower() and len(d.data) > n + (stop - start)  # inserted, nothing lost
        read = read_letters(d.data[start:stop])
        scores.append(letter_accuracy(collapse_doubles(spelling(word)), read))
    assert np.mean(scores) >= 0.9, scores
    # a sentence of unknown words alone: the shortest model motion, then the letters
    for text in ("Hippopotamus!", "Hippopotamus ?"):
        [alone] = list(token_stream(generator, text, known=known, stream=False))
        assert alone.finest_length == 1 and alone.spelled == (("Hippopotamus", 1),)
    [sz] = list(token_stream(generator, "my name ß", known=known, stream=False))  # no crash
    assert sz.spelled[0][0] == "ß"
    # without the plan nothing is spelled: the stream carries no words
    assert all(c.spelled == () for c in token_stream(generator, "my name Zoe", chunk_tokens=3))


def test_the_embedded_dictionary_spells_only_the_names_of_synthsign_sentences() -> None:
    """English forms the dictionary signs under their lemma (HAS -> HAVE, HIM -> HE,
    CHILDREN -> CHILD) are signed, not fingerspelled: only the corpus' names are spelled."""
    from robostar_data.synth import SynthSign
    from robostar_generator.assets import default_generator

    dictionary = SignRetriever.load(default_generator() / "retrieval.json")
    known = lambda w: dictionary.lookup(w) is not None  # noqa: E731
    corpus = SynthSign(0, n_sentences=400)
    spelled = {w for t in corpus.sentences("train") for w, _ in plan_spelling(t, known).words}
    assert spelled, "SynthSign's names are spelled"
    assert all(w[:1].isupper() for w in spelled), sorted(w for w in spelled if w[:1].islower())
    for word, lemma in (("has", "HAVE"), ("him", "HE"), ("children", "CHILD"), ("men", "MAN")):
        assert dictionary.lookup(word) == lemma
