"""Message <-> library conversions round-trip and reject malformed messages."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("robostar_msgs")

from robostar_core import interfaces as I

VOCAB = {"body": 96, "left_hand": 192, "right_hand": 192}


def make(L: int = 10, avail: int | None = None) -> I.UtteranceTokens:
    rng = np.random.default_rng(0)
    lens = tuple(max(1, -(-L // d)) for d in (8, 4, 2, 1))
    avail = L if avail is None else avail
    n = sum(lens[:-1]) + avail
    toks = {p: rng.integers(0, k, n) for p, k in VOCAB.items()}
    return I.UtteranceTokens(
        (8, 4, 2, 1),
        lens,
        toks,
        VOCAB,
        finest_available=avail,
        utterance_id="u-1",
        text="hi",
        model_id="m",
    )


@pytest.mark.parametrize("avail", [None, 0, 7])
def test_sign_tokens_round_trip(avail: int | None) -> None:
    pyr = make(10, avail)
    back = I.pyramid_from_msg(I.pyramid_msg(pyr))
    assert back.scale_lengths == (2, 3, 5, 10)
    assert back.complete == (avail is None)
    for p in VOCAB:
        np.testing.assert_array_equal(back.tokens[p], pyr.tokens[p])
    assert back.scale(1)["body"].tolist() == pyr.tokens["body"][2:5].tolist()


def test_spelled_words_round_trip_and_are_validated() -> None:
    pyr = make(10)
    pyr.spelled = (("Zoe", 12), ("42", 40))
    back = I.pyramid_from_msg(I.pyramid_msg(pyr))
    assert back.spelled == (("Zoe", 12), ("42", 40))
    assert I.pyramid_from_msg(I.pyramid_msg(make(10))).spelled == ()
    msg = I.pyramid_msg(pyr)
    msg.spelled_at_frames = [12]
    with pytest.raises(I.InvalidMessageError, match="spelled_words has 2"):
        I.pyramid_from_msg(msg)
    msg = I.pyramid_msg(pyr)
    msg.spelled_at_frames = [12, 41]  # past the 10 x 4 decoded frames
    with pytest.raises(I.InvalidMessageError, match=r"not in \[0, 40\]"):
        I.pyramid_from_msg(msg)
    for bad in ("", "--", "東京", "x" * 65, "7" * 13):  # "7" * 13 spells 65 letters
        msg = I.pyramid_msg(pyr)
        msg.spelled_words = [bad, "42"]
        with pytest.raises(I.InvalidMessageError, match="must spell 1 to 64 letters"):
            I.pyramid_from_msg(msg)
    msg = I.pyramid_msg(pyr)
    msg.spelled_words, msg.spelled_at_frames = ["Zoë", "Straße"], [1, 2]  # spelled Z-O-E, ...
    assert I.pyramid_from_msg(msg).spelled == (("Zoë", 1), ("Straße", 2))
    msg.spelled_words, msg.spelled_at_frames = ["ab"] * 9, [1] * 9
    with pytest.raises(I.InvalidMessageError, match="at most 8"):
        I.pyramid_from_msg(msg)


def test_text_arrival_round_trips_and_is_validated() -> None:
    pyr = make(10)
    assert I.pyramid_from_msg(I.pyramid_msg(pyr)).text_received is None  # 0 on the wire
    pyr.text_received = 1_766_390_000.125  # ROS time [s]
    assert I.pyramid_from_msg(I.pyramid_msg(pyr)).text_received == pytest.approx(
        1_766_390_000.125, abs=1e-6
    )
    for bad in (float("nan"), float("inf"), -1.0):
        msg = I.pyramid_msg(pyr)
        msg.text_received = bad
        with pytest.raises(I.InvalidMessageError, match="text_received"):
            I.pyramid_from_msg(msg)


def test_malformed_sign_tokens_are_rejected() -> None:
    msg = I.pyramid_msg(make(10))
    msg.left_hand_tokens = [*list(msg.left_hand_tokens)[:-1], 192]
    with pytest.raises(I.InvalidMessageError, match="outside"):
        I.pyramid_from_msg(msg)
    msg = I.pyramid_msg(make(10))
    msg.scale_lengths = [2, 3, 6, 10]
    with pytest.raises(I.InvalidMessageError, match="ceil"):
        I.pyramid_from_msg(msg)
    msg = I.pyramid_msg(make(10))
    msg.body_tokens = list(msg.body_tokens)[:-2]
    with pytest.raises(I.InvalidMessageError, match="body_tokens"):
        I.pyramid_from_msg(msg)
    msg = I.pyramid_msg(make(10, 4))
    msg.complete = True
    with pytest.raises(I.InvalidMessageError, match="complete"):
        I.pyramid_from_msg(msg)


def test_motion_clip_round_trip_and_validation() -> None:
    x = np.random.default_rng(1).normal(size=(7, 133)).astype(np.float32)
    data, fps = I.motion_from_clip_msg(I.motion_clip_msg(x, 24.0, text="a"))
    np.testing.assert_array_equal(data, x)
    assert fps == 24.0
    bad = I.motion_clip_msg(x, 24.0)
    bad.data = [*list(bad.data)[:-1], float("nan")]
    with pytest.raises(I.InvalidMessageError, match="non-finite"):
        I.motion_from_clip_msg(bad)
    bad = I.motion_clip_msg(x, 24.0)
    bad.num_frames = 8
    with pytest.raises(I.InvalidMessageError, match="expected"):
        I.motion_from_clip_msg(bad)


def test_joint_state_validation() -> None:
    msg = I.joint_state_msg(["a", "b"], np.array([0.1, 0.2]), np.array([0.0, 1.0]))
    s = I.joint_sample_from_msg(msg, known=["a", "b", "c"])
    assert s.names == ("a", "b") and s.velocities.tolist() == [0.0, 1.0]
    with pytest.raises(I.InvalidMessageError, match="unknown"):
        I.joint_sample_from_msg(msg, known=["a"])
    msg.position = [0.1]
    with pytest.raises(I.InvalidMessageError, match="position"):
        I.joint_sample_from_msg(msg)
    msg = I.joint_state_msg(["a"], np.array([np.inf]))
    with pytest.raises(I.InvalidMessageError, match="non-finite"):
        I.joint_sample_from_msg(msg)


def test_every_node_builds_its_events_from_the_core_states() -> None:
    from robostar_msgs.msg import PipelineEvent

    from robostar_core.events import EventState
    from robostar_core.interfaces import event_msg

    ev = event_msg("asr", EventState.FAILED, text="hi", detail="source: gone")
    assert isinstance(ev, PipelineEvent)
    assert (ev.stage, ev.state, ev.text, ev.detail) == (
        "asr",
        PipelineEvent.FAILED,
        "hi",
        "source: gone",
    )
    assert event_msg("retarget", 2, utterance_id="u1").state == PipelineEvent.FINISHED
    with pytest.raises(ValueError, match="7"):
        event_msg("generator", 7)  # not a pipeline-event state
