"""The lexicon-concatenation baseline: plan, rest trimming, medoid choice, concatenation."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_baselines.errors import BaselineInputError
from robostar_baselines.lexicon import LexiconConcatenation, medoid, min_jerk
from robostar_core.motion import Motion
from robostar_core.motion.transition import trim_rest


def _clip(level: float, *, rest: int = 5, ramp: int = 4, hold: int = 6) -> np.ndarray:
    """Rest -> ramp to ``level`` on the right-arm dims -> hold -> ramp back -> rest."""
    u = min_jerk(np.linspace(0, 1, ramp))
    prof = np.concatenate([np.zeros(rest), u, np.ones(hold), u[::-1], np.zeros(rest)])
    x = np.zeros((len(prof), 133), np.float32)
    x[:, 21:27] = level * prof[:, None]  # right shoulder / elbow (body joints 17, 19)
    return x


def _dictionary() -> dict[str, list[Motion]]:
    return {
        "hello": [Motion(_clip(0.4), 24.0, text="hello")],
        "friend": [Motion(_clip(a), 24.0, text="friend") for a in (0.2, 0.25, 0.9)],
        "fall_season": [Motion(_clip(-0.3), 24.0, text="fall")],
    }


def test_trim_rest_keeps_the_active_part() -> None:
    x = _clip(0.5, rest=7, ramp=4, hold=6)
    t = trim_rest(x, active_fraction=0.95)
    assert (t[:, 21] >= 0.95 * 0.5).all()
    assert len(t) == 6 + 2  # the hold plus the last / first ramp frame, which reach the hold
    assert len(trim_rest(x, active_fraction=0.1)) > len(t)
    flat = np.zeros((9, 133), np.float32)
    assert len(trim_rest(flat)) == 9  # nothing moves: nothing to trim


def test_medoid_is_the_central_instance() -> None:
    clips = [_clip(a) for a in (0.2, 0.25, 0.9)]
    assert medoid(clips) == 1
    assert medoid(clips[:2]) == 0


def test_plan_signs_spells_and_drops_in_sentence_order() -> None:
    lex = LexiconConcatenation(_dictionary(), spell=lambda w: _clip(0.1))
    plan = lex.plan("Hello, the friends in the fall, Zoe!")
    assert plan.items == [
        ("Hello,", "sign:HELLO"),
        ("the", "drop"),
        ("friends", "sign:FRIEND"),  # lemma fallback
        ("in", "drop"),
        ("the", "drop"),
        ("fall,", "sign:FALL"),  # matched by the entry's written form
        ("Zoe!", "spell"),
    ]
    assert plan.signed == ["HELLO", "FRIEND", "FALL"]
    assert LexiconConcatenation(_dictionary()).plan("Zoe 42").items == [
        ("Zoe", "spell"),
        ("42", "spell"),
    ]
    off = LexiconConcatenation(_dictionary(), spell=lambda w: _clip(0.1), fingerspell=False)
    assert off.plan("Zoe hello").items == [("Zoe", "drop"), ("hello", "sign:HELLO")]


def test_unknown_words_are_fingerspelled_in_place_with_asl_letters() -> None:
    from robostar_core.motion.fingerspelling import read_letters

    lex = LexiconConcatenation(_dictionary(), rest_frames=4)
    m = lex.generate("hello Zoe friend")
    # the right hand reads Z O E, between the two signs (their blocks come before and after)
    spelled = np.flatnonzero(np.abs(m.data[:, 75:120]).sum(1) > 1e-3)
    assert read_letters(m.data[spelled[0] : spelled[-1] + 1]) == ["Z", "O", "E"]
    start = {k: next(i for i in range(len(m.data)) if np.allclose(m.data[i], lex.signs[k][0]))
             for k in ("HELLO", "FRIEND")}  # fmt: skip
    assert start["HELLO"] < spelled[0] and spelled[-1] < start["FRIEND"]
    assert lex.generate("hello Zoe friend").n_frames == m.n_frames  # deterministic
    off = LexiconConcatenation(_dictionary(), rest_frames=4, fingerspell=False)
    assert off.generate("hello Zoe friend").n_frames < m.n_frames


def test_generate_concatenates_the_trimmed_signs_from_rest_to_rest() -> None:
    lex = LexiconConcatenation(_dictionary(), rest_frames=4)
    m = lex.generate("hello friend")
    assert isinstance(m, Motion) and m.fps == 24.0 and m.text == "hello friend"
    np.testing.assert_allclose(m.data[:4], 0.0)
    np.testing.assert_allclose(m.data[-4:], 0.0)
    for key in ("HELLO", "FRIEND"):  # every sign appears as a contiguous, unchanged block
        sign = lex.signs[key]
        hits = [i for i in range(len(m.data) - len(sign) + 1)
                if np.allclose(m.data[i : i + len(sign)], sign)]  # fmt: skip
        assert hits, key
    np.testing.assert_allclose(lex.signs["FRIEND"][0, 21], 0.25)  # the medoid instance
    steps = np.abs(np.diff(m.data[:, 21]))
    assert steps.max() < 0.5 * 0.4  # minimum-jerk transitions over several frames, no jumps
    assert lex.generate("the in on").n_frames == 8  # nothing to sign: rest only


def test_empty_dictionary_is_refused() -> None:
    with pytest.raises(BaselineInputError, match="non-empty dictionary"):
        LexiconConcatenation({})


def test_on_synthsign_it_beats_a_static_pose_and_reads_the_text() -> None:
    """Behaviour on real corpus data: closer to each sentence than rest, and to its own."""
    from robostar_data.synth import SynthSign
    from robostar_eval.geometry import MetricJoints, geometry_scores
    from robostar_eval.text_dependence import text_dependence

    corpus = SynthSign(0, n_sentences=200, n_oov=0)
    gt = corpus.split("val")[:8]
    lex = LexiconConcatenation.from_synthsign(corpus)
    preds = [MetricJoints.from_motion(lex.generate(m.text).data) for m in gt]
    static = [MetricJoints.from_motion(np.repeat(lex.rest[None], m.n_frames, 0)) for m in gt]
    refs = [MetricJoints.from_motion(m.data) for m in gt]
    ours = geometry_scores(preds, refs).summary()
    rest = geometry_scores(static, refs).summary()
    assert ours["jpe_body"] < rest["jpe_body"] and ours["jpe_hand"] < rest["jpe_hand"]
    assert text_dependence(preds, refs, block=8).top1 >= 0.5
