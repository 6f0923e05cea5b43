"""ReferenceScheduler: stamps at the motion rate, ordering, stalls, last-frame flag."""

from __future__ import annotations

import numpy as np
import pytest

from robostar_retarget.schedule import ReferenceScheduler, ScheduleError


def frames(k: int, n: int = 3, start: float = 0.0) -> np.ndarray:
    return start + np.arange(k)[:, None] * 0.1 * np.ones((1, n))


def drain(s: ReferenceScheduler, t0: float, t1: float, dt: float = 0.01):
    out, t = [], t0
    while t <= t1:
        out += s.due(t)
        t += dt
    return out


def test_stamps_are_evenly_spaced_and_released_lead_early() -> None:
    s = ReferenceScheduler(24.0, lead=0.25)
    t0 = s.begin("a", now=10.0)
    assert t0 == pytest.approx(10.25)
    s.push("a", frames(10), now=10.0)
    s.end("a", now=10.0)
    assert s.due(10.0 - 1e-6) == []
    out = drain(s, 10.0, 11.0)
    stamps = [f.stamp for f in out]
    np.testing.assert_allclose(np.diff(stamps), 1 / 24.0)
    assert [f.last for f in out] == [False] * 9 + [True]
    np.testing.assert_allclose(out[3].velocities, 0.1 * 24.0)
    assert out[0].velocities.tolist() == [0.0, 0.0, 0.0]


def test_velocities_are_central_differences_inside_an_utterance() -> None:
    """Zero on the first frame (reached from rest), (q[k+1] - q[k-1]) fps / 2 inside, backward on
    the last; pushed in uneven chunks, so a chunk boundary changes nothing."""
    s = ReferenceScheduler(24.0, lead=0.25)
    s.begin("a", now=0.0)
    t = np.arange(12) / 24.0
    q = np.stack([np.sin(3.0 * t), t**2, np.cos(t)], axis=1)
    for chunk in (q[:1], q[1:5], q[5:6], q[6:]):
        s.push("a", chunk, now=0.0)
    s.end("a", now=0.0)
    v = np.stack([f.velocities for f in drain(s, 0.0, 1.0)])
    expected = np.gradient(q, 1 / 24.0, axis=0)
    expected[0] = 0.0
    np.testing.assert_allclose(v[1:], expected[1:], rtol=1e-12, atol=1e-12)
    assert v[0].tolist() == [0.0, 0.0, 0.0]


def test_utterances_never_overlap_and_keep_order() -> None:
    s = ReferenceScheduler(10.0, lead=0.1, gap=0.5)
    s.begin("a", now=0.0)
    s.push("a", frames(10), now=0.0)
    s.end("a", now=0.0)
    s.begin("b", now=0.0)
    s.push("b", frames(5), now=0.0)
    s.end("b", now=0.0)
    out = drain(s, 0.0, 5.0)
    assert [f.utterance_id for f in out] == ["a"] * 10 + ["b"] * 5
    a_end = out[9].stamp
    assert out[10].stamp >= a_end + 1 / 10.0 + 0.5 - 1e-9


def test_late_frames_stall_instead_of_jumping() -> None:
    s = ReferenceScheduler(10.0, lead=0.1)
    s.begin("a", now=0.0)
    s.push("a", frames(3), now=0.0)
    out = drain(s, 0.0, 0.3)
    # the decoder falls behind: the next frames arrive 2 s late
    s.push("a", frames(3, start=1.0), now=2.0)
    s.end("a", now=2.0)
    out += drain(s, 2.0, 3.0)
    stamps = np.array([f.stamp for f in out])
    assert np.all(np.diff(stamps) >= 1 / 10.0 - 1e-9)
    assert stamps[3] >= 2.0  # rescheduled after the stall, not in the past
    np.testing.assert_allclose(np.diff(stamps[3:]), 0.1)
    # the stall is counted from the first late frame on (the last one carries the total):
    # frame 2 was held back (one frame per open utterance) until frame 3 arrived
    assert [f.stalls for f in out] == [0, 0, 1, 1, 1, 1]
    planned_stamp_of_frame_2 = 0.1 + 2 * 0.1  # begin at now + lead, then 1 / fps apart
    assert out[-1].stall_s == pytest.approx(stamps[2] - planned_stamp_of_frame_2)
    # a slow start is not a stall
    s.begin("b", now=10.0)
    s.push("b", frames(2), now=11.0)
    s.end("b", now=11.0)
    assert [f.stalls for f in drain(s, 11.0, 12.0)] == [0, 0]


def test_protocol_errors() -> None:
    s = ReferenceScheduler(24.0, max_frames=5)
    with pytest.raises(ScheduleError, match="not open"):
        s.push("x", frames(1), now=0.0)
    s.begin("x", now=0.0)
    with pytest.raises(ScheduleError, match="already open"):
        s.begin("x", now=0.0)
    with pytest.raises(ScheduleError, match="buffer full"):
        s.push("x", frames(6), now=0.0)


def test_a_sentence_that_does_not_fit_is_refused_whole() -> None:
    s = ReferenceScheduler(10.0, lead=0.0, gap=0.0, max_frames=100)
    s.begin("a", now=0.0, expected_frames=70)
    s.push("a", frames(30), now=0.0)  # streamed: 40 more to come, reserved
    with pytest.raises(ScheduleError, match="refused before any frame"):
        s.begin("b", now=0.0, expected_frames=31)  # 30 buffered + 40 reserved + 31 > 100
    assert "b" not in {f.utterance_id for f in s._queue}
    s.push("a", frames(40), now=0.0)  # a's own reservation always fits
    s.end("a", now=0.0)
    s.begin("c", now=0.0, expected_frames=30)  # 70 + 30 = 100 fits exactly
    s.push("c", frames(30), now=0.0)
    s.end("c", now=0.0)
    out = drain(s, 0.0, 100.0)
    assert [f.utterance_id for f in out] == ["a"] * 70 + ["c"] * 30
    assert sum(f.last for f in out) == 2


def test_unannounced_pushes_cannot_take_reserved_frames() -> None:
    s = ReferenceScheduler(10.0, max_frames=50)
    s.begin("a", now=0.0, expected_frames=40)
    s.begin("clip", now=0.0)  # length unknown: checked push by push
    with pytest.raises(ScheduleError, match="buffer full"):
        s.push("clip", frames(11), now=0.0)  # only 10 are not reserved by "a"
    s.push("clip", frames(10), now=0.0)


def test_a_start_delay_below_the_lead_starts_sooner_and_releases_the_first_frames_at_once() -> None:
    """start_delay 0.03 with lead 0.25: on an idle schedule the first frame is stamped 0.03 s
    after admission and is due at once, with every frame whose stamp is within the lead; the
    rest still goes out 0.25 s before its stamp, and a frame that comes too late for the start
    delay stalls the utterance by exactly its lateness."""
    s = ReferenceScheduler(24.0, lead=0.25, start_delay=0.03)
    assert s.begin("a", now=10.0) == pytest.approx(10.03)
    s.push("a", frames(20), now=10.0)
    now = s.due(10.0)
    assert [f.index for f in now] == list(range(6))  # stamps 10.03 .. 10.24: within 0.25
    assert now[0].stamp == pytest.approx(10.03)
    later = s.due(10.03 + 6 / 24 - 0.25 + 1e-9)
    assert [f.index for f in later] == [6]
    # the next frames come 0.2 s after their stamp minus the start delay: a 0.2 s stall
    t_late = 10.03 + 19 / 24 - 0.03 + 0.2
    s.push("a", frames(3), now=t_late)
    s.end("a", now=t_late)
    rest = drain(s, 10.4, 12.0)
    assert rest[-1].stalls == 1
    assert rest[-1].stall_s == pytest.approx(0.2, abs=1e-9)
    stamps = [f.stamp for f in [*now, *later, *rest]]
    assert np.all(np.diff(stamps) >= 1 / 24.0 - 1e-9)


def test_start_delay_above_the_lead_is_refused() -> None:
    with pytest.raises(ValueError, match="start_delay"):
        ReferenceScheduler(24.0, lead=0.1, start_delay=0.2)
