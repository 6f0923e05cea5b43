"""ASL fingerspelling in the motion format: letters, timing, J/Z movement, splicing, reading."""

import numpy as np
import pytest

from robostar_core.motion import layout
from robostar_core.motion.errors import FingerspellingError
from robostar_core.motion.fingerspelling import (
    FINGERSPELL_LOCATION,
    LETTERS,
    Fingerspeller,
    FingerspellingTiming,
    StreamSplicer,
    collapse_doubles,
    default_alphabet,
    insert,
    letter_accuracy,
    read_letters,
    spelling,
)
from robostar_core.motion.fk import BuiltinSkeleton

FPS = layout.DEFAULT_FPS


@pytest.fixture(scope="module")
def speller() -> Fingerspeller:
    return Fingerspeller()


def _signing(T: int, seed: int = 0) -> np.ndarray:
    """A smooth stand-in for signed motion: slow sinusoids on every dimension [rad]."""
    rng = np.random.default_rng(seed)
    t = np.arange(T)[:, None] / FPS
    amp, freq, phase = rng.uniform(0, 0.3, 133), rng.uniform(0.2, 1.0, 133), rng.uniform(0, 6, 133)
    return (amp * np.sin(2 * np.pi * freq * t + phase)).astype(np.float32)


def _wrist(data: np.ndarray) -> np.ndarray:
    return BuiltinSkeleton().forward(data).joint("right_wrist")


def test_spelling_letters_digits_and_bad_words():
    assert spelling("Zoe") == ("Z", "O", "E")
    assert spelling("R2-D2") == ("R", "2", "D", "2")
    assert spelling("3") == tuple("THREE")
    assert spelling("don't") == tuple("DONT")
    assert spelling("Zoë") == ("Z", "O", "E") and spelling("Straße") == tuple("STRASSE")
    for bad in ("", "!?", "東京"):
        with pytest.raises(FingerspellingError, match="cannot fingerspell"):
            spelling(bad)


def test_each_letter_is_held_with_its_handshape_at_four_letters_per_second(speller):
    word = speller.spell("cab", fps=FPS)
    assert word.symbols == ("C", "A", "B")
    alphabet = default_alphabet()
    for sym, (a, b) in zip(word.symbols, word.holds, strict=True):
        np.testing.assert_allclose(
            word.data[a:b, layout.RIGHT_HAND], alphabet.poses[sym][None].repeat(b - a, 0), atol=1e-6
        )
    # letter period = onset to onset: fps / 4 frames
    onsets = np.diff([a for a, _ in word.holds])
    assert set(onsets.tolist()) == {round(FPS / 4)}
    # at the fingerspelling place: beside the right shoulder, drifting outward (-x)
    w = _wrist(word.data)
    assert np.linalg.norm(w[0] - np.array(FINGERSPELL_LOCATION)) < 0.03
    assert w[-1, 0] < w[0, 0]


def test_j_and_z_move_while_static_letters_stay(speller):
    word = speller.spell("AJZB", fps=FPS)
    w = _wrist(word.data)

    def travel(i: int) -> float:
        a, b = word.holds[i]
        return float(np.linalg.norm(np.diff(w[a:b], axis=0), axis=-1).sum())

    assert travel(0) < 0.005 and travel(3) < 0.005
    assert travel(1) > 0.05 and travel(2) > 0.1
    # both as the signer sees them: J goes down; Z's strokes go to the signer's right (-x),
    # diagonally back to the left, then right again
    a, b = word.holds[1]
    assert w[b - 1, 1] < w[a, 1] - 0.03 and w[b - 1, 0] > w[a, 0] + 0.01  # hook to the midline
    a, b = word.holds[2]
    dx = np.sign(np.round(np.diff(w[a:b, 0]), 4))
    strokes = [int(s) for i, s in enumerate(dx) if s != 0 and (i == 0 or s != dx[i - 1])]
    assert [s for i, s in enumerate(strokes) if i == 0 or s != strokes[i - 1]] == [-1, 1, -1]
    # movement letters take longer than static ones
    assert np.diff(word.holds[2]) > 2 * np.diff(word.holds[0])


def test_timing_is_a_parameter():
    slow = Fingerspeller(timing=FingerspellingTiming(letters_per_second=2.0)).spell("abc", fps=FPS)
    fast = Fingerspeller(timing=FingerspellingTiming(letters_per_second=6.0)).spell("abc", fps=FPS)
    assert np.diff([a for a, _ in slow.holds]).tolist() == [12, 12]
    assert np.diff([a for a, _ in fast.holds]).tolist() == [4, 4]
    with pytest.raises(FingerspellingError, match="letters_per_second"):
        FingerspellingTiming(letters_per_second=0.0)


def test_insert_splices_at_a_quiet_frame_with_smooth_transitions(speller):
    base = _signing(120)
    out, placed = insert(base, [("hello", 60)], fps=FPS, speller=speller)
    ((word, start),) = placed
    a, b = word.holds[0][0] + start, word.holds[-1][1] + start
    n = len(out) - len(base)
    # the motion before and after the word is the original, shifted by the inserted frames;
    # the splice point moved at most 0.25 s from the requested frame
    cut = next(i for i in range(len(base)) if not np.array_equal(out[i], base[i]))
    assert abs(cut - 60) <= round(0.25 * FPS)
    np.testing.assert_array_equal(out[cut + n :], base[cut:])
    assert read_letters(out[a:b]) == collapse_doubles(word.symbols)
    # no jump anywhere: the largest frame-to-frame change stays that of the word itself
    step = np.abs(np.diff(out, axis=0)).max(axis=1)
    inside = np.abs(np.diff(word.data, axis=0)).max()
    assert step.max() <= inside + 1e-5


def test_streamed_splice_equals_the_whole_splice(speller):
    base = _signing(150, seed=3)
    words = [("Zoe", 40), ("7", 110), ("end", 500)]
    whole, _ = insert(base, words, fps=FPS, speller=speller)
    rng = np.random.default_rng(1)
    for _ in range(3):
        splicer = StreamSplicer(words, fps=FPS, speller=speller)
        cuts = np.sort(rng.choice(np.arange(1, 150), size=6, replace=False))
        parts = [splicer.push(c) for c in np.split(base, cuts)] + [splicer.finish()]
        np.testing.assert_array_equal(np.concatenate(parts), whole)
    # a word planned past the end is appended, returning to the last pose
    np.testing.assert_array_equal(whole[-1], base[-1])


def test_empty_motion_and_bad_words():
    out, placed = insert(np.zeros((0, 133), np.float32), [("ok", 0)])
    ((word, start),) = placed
    assert read_letters(out[start : start + len(word.data)]) == ["O", "K"]
    with pytest.raises(FingerspellingError):
        StreamSplicer([("--", 3)])


def test_fifty_random_words_read_back_from_spliced_motion(speller):
    """The letter reader finds >= 90 % of the letters of 50 random words, in order."""
    rng = np.random.default_rng(0)
    scores = []
    for i in range(50):
        word = "".join(rng.choice(list(LETTERS), size=int(rng.integers(3, 9))))
        base = _signing(96, seed=i)
        out, placed = insert(base, [(word, int(rng.integers(10, 90)))], fps=FPS, speller=speller)
        ((spelled, start),) = placed
        seg = out[start : start + len(spelled.data)]
        scores.append(letter_accuracy(collapse_doubles(spelled.symbols), read_letters(seg)))
    assert np.mean(scores) >= 0.9, scores


def test_letter_accuracy():
    assert letter_accuracy(list("ABC"), list("ABC")) == 1.0
    assert letter_accuracy(list("ABC"), list("AXC")) == pytest.approx(1 / 3)
    assert letter_accuracy(list("ABC"), list("AC")) == pytest.approx(2 / 3)
    assert letter_accuracy(list("AB"), []) == 0.0


def test_transition_speed_bound() -> None:
    from robostar_core.motion.transition import max_frames, transition

    rng = np.random.default_rng(5)
    for _ in range(20):
        a, b = rng.uniform(-1.5, 1.5, (2, 133)).astype(np.float32)
        frames = np.concatenate([a[None], transition(a, b, fps=FPS, max_speed=7.0), b[None]])
        step = np.abs(np.diff(frames[:, :120], axis=0)).max()
        assert step <= 7.0 / FPS + 1e-4 or len(frames) - 2 == max_frames(FPS)
        assert len(frames) - 2 >= len(transition(a, b, fps=FPS))  # never shorter than without


def test_adjacent_words_are_spelled_without_leaving_the_place(speller) -> None:
    base = _signing(60, seed=7)
    out, placed = insert(base, [("Zoe", 30), ("Smith", 30)], fps=FPS, speller=speller)
    (zoe, a), (smith, b) = placed
    assert b > a + len(zoe.data)  # one after the other, with a pause between
    w = _wrist(out[a : b + len(smith.data)])
    assert np.linalg.norm(w - np.array(FINGERSPELL_LOCATION), axis=1).max() < 0.12
    assert read_letters(out[a : b + len(smith.data)]) == list("ZOESMITH")


def test_a_doubled_letter_slides_outward_and_reads_once(speller) -> None:
    word = speller.spell("ALLY", fps=FPS)
    w = _wrist(word.data)
    (a1, b1), (a2, b2) = word.holds[1], word.holds[2]
    np.testing.assert_array_equal(word.data[a2, 75:120], word.data[a1, 75:120])  # same shape
    slide = w[b2 - 1, 0] - w[a2, 0]
    assert slide < -0.02  # outward (-x) while the second L is held; the first L stays put
    assert abs(w[b1 - 1, 0] - w[a1, 0]) < 0.005
    assert read_letters(word.data) == ["A", "L", "Y"]


def test_words_planned_close_together_share_one_splice(speller) -> None:
    base = _signing(80, seed=2)
    out, placed = insert(base, [("Zoe", 30), ("Smith", 33)], fps=FPS, speller=speller)
    (_, a), (smith, b) = placed
    w = _wrist(out[a : b + len(smith.data)])
    assert np.linalg.norm(w - np.array(FINGERSPELL_LOCATION), axis=1).max() < 0.12
    assert len(out) - len(base) < speller.max_frames("Zoe") + speller.max_frames("Smith")


@pytest.mark.parametrize("fps", [24.0, 30.0, 60.0, 200.0])
def test_max_frames_bounds_what_a_splice_adds(fps: float) -> None:
    speller = Fingerspeller()
    rng = np.random.default_rng(int(fps))
    for _ in range(4):
        words = ["".join(rng.choice(list(LETTERS), size=int(rng.integers(1, 9)))) for _ in range(4)]
        base = _signing(int(3 * fps), seed=int(fps))
        at = sorted(int(f) for f in rng.integers(0, len(base) + 5, size=4))
        out, _ = insert(base, list(zip(words, at, strict=True)), fps=fps, speller=speller)
        assert len(out) - len(base) <= sum(speller.max_frames(w, fps=fps) for w in words)


def test_streaming_frame_by_frame_equals_the_whole_splice(speller) -> None:
    rng = np.random.default_rng(11)
    for case in range(6):
        base = _signing(int(rng.integers(0, 90)), seed=case)
        words = [(w, int(rng.integers(0, 100))) for w in ("ab", "Zoe", "7", "jazz")[: case % 4 + 1]]
        whole, placed = insert(base, words, fps=FPS, speller=speller)
        splicer = StreamSplicer(words, fps=FPS, speller=speller)
        parts = [splicer.push(base[i : i + 1]) for i in range(len(base))] + [splicer.finish()]
        np.testing.assert_array_equal(np.concatenate(parts), whole)
        assert [s for _, s in splicer.placed] == [s for _, s in placed]
