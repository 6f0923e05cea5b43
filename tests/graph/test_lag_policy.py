"""The lag policy in the reference scheduler: bounded lag, drops, tempo within speed limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robostar_retarget.lag import LagPolicy
from robostar_retarget.schedule import LagDropError, ReferenceScheduler

from .test_schedule import drain

FPS = 10.0


def frames(k: int, n: int = 2, slope: float = 0.01) -> np.ndarray:
    return np.arange(k)[:, None] * slope * np.ones((1, n))


def sentence(s: ReferenceScheduler, uid: str, now: float, k: int = 40, **kw):
    """Admit and push a whole k-frame sentence whose text arrived at ``now``."""
    adm = s.admit(uid, now, expected_frames=k, text_time=now, **kw)
    s.push(uid, frames(k), now)
    s.end(uid, now)
    return adm


def test_policy_tempo_and_gap_ramp_between_the_two_lags() -> None:
    p = LagPolicy(max_lag_s=6.0, catch_up_lag_s=2.0, max_tempo=1.3, min_gap_s=0.1)
    assert p.tempo(0.0) == p.tempo(2.0) == 1.0
    assert p.tempo(4.0) == pytest.approx(1.15)
    assert p.tempo(6.0) == p.tempo(60.0) == pytest.approx(1.3)
    assert p.gap(0.0, 0.3) == 0.3 and p.gap(6.0, 0.3) == pytest.approx(0.1)
    assert p.gap(6.0, 0.05) == 0.05  # never longer than the scheduler's own gap
    assert not p.too_late(6.0) and p.too_late(6.01)
    unbounded = LagPolicy(max_lag_s=math.inf)
    assert unbounded.tempo(1e6) == 1.0 and not unbounded.too_late(1e6)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"drop": "middle"}, "drop"),
        ({"max_lag_s": 0.0}, "max_lag_s"),
        ({"max_lag_s": float("nan")}, "max_lag_s"),
        ({"catch_up_lag_s": 9.0}, "catch_up_lag_s"),
        ({"max_tempo": 0.9}, "max_tempo"),
        ({"min_gap_s": -1.0}, "min_gap_s"),
    ],
)
def test_bad_policies_raise(kw: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        LagPolicy(**kw)


def test_without_a_policy_nothing_is_dropped_and_tempo_stays_one() -> None:
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.3)
    adms = [sentence(s, f"u{i}", now=0.5 * i) for i in range(6)]  # 4 s each, every 0.5 s
    assert all(a.tempo == 1.0 for a in adms) and adms[-1].lag_s > 15.0
    out = drain(s, 0.0, 40.0)
    assert [f.utterance_id for f in out if f.last] == [f"u{i}" for i in range(6)]


def test_drop_newest_refuses_the_late_sentence_and_keeps_the_waiting_one() -> None:
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.3, policy=LagPolicy(max_lag_s=5.0, drop="newest"))
    sentence(s, "a", now=0.0)  # plays 0.1 .. 4.1
    b = sentence(s, "b", now=0.5)  # starts after a: lag 3.9 s, admitted faster
    assert b.lag_s == pytest.approx(4.1 - 0.5 + b.gap_s) and b.tempo > 1.0
    with pytest.raises(LagDropError, match="max_lag_s 5") as err:
        s.admit("c", 1.0, expected_frames=40, text_time=1.0)
    assert err.value.lag_s > 5.0
    out = drain(s, 0.0, 20.0)
    assert [f.utterance_id for f in out if f.last] == ["a", "b"]


def test_drop_oldest_skips_ahead_and_the_later_ones_move_up() -> None:
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.3, policy=LagPolicy(max_lag_s=5.0, drop="oldest"))
    sentence(s, "a", now=0.0)
    b = sentence(s, "b", now=0.5)
    c = sentence(s, "c", now=1.0)  # would start ~7.5 s after b's end: b is dropped
    assert [d.utterance_id for d in c.dropped] == ["b"]
    assert "drop=oldest" in c.dropped[0].reason and c.dropped[0].lag_s > 5.0
    assert c.lag_s <= 5.0 and c.start == pytest.approx(b.start, abs=0.1)  # c takes b's place
    out = drain(s, 0.0, 20.0)
    assert [f.utterance_id for f in out if f.last] == ["a", "c"]
    assert "b" not in {f.utterance_id for f in out}
    stamps = np.array([f.stamp for f in out])
    assert np.all(np.diff(stamps) > 0)  # still in order, never overlapping


def test_a_sentence_is_dropped_when_the_one_playing_ends_too_late() -> None:
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.3, policy=LagPolicy(max_lag_s=2.0))
    sentence(s, "long", now=0.0, k=100)  # 10 s
    s.due(1.0)  # it is playing: never dropped
    with pytest.raises(LagDropError, match="being performed ends too late"):
        s.admit("next", 1.0, expected_frames=10, text_time=1.0)


def test_lag_is_bounded_for_a_steady_speaker() -> None:
    """A sentence every 2.5 s, each 4.5 s of motion: every admitted one starts within the
    bound, every one is either played or dropped, and the tempo rises when behind."""
    pol = LagPolicy(max_lag_s=6.0, catch_up_lag_s=2.0, max_tempo=1.3)
    s = ReferenceScheduler(24.0, lead=0.25, gap=0.3, policy=pol)
    admitted, dropped, refused = {}, set(), set()
    out = []
    for i in range(40):
        now = 2.5 * i
        out += drain(s, now - 2.5 + 0.01, now, dt=0.02) if i else []
        try:
            adm = sentence(s, f"u{i}", now=now, k=108)  # 4.5 s at 24 fps
        except LagDropError:
            refused.add(f"u{i}")
            continue
        admitted[f"u{i}"] = adm
        dropped |= {d.utterance_id for d in adm.dropped}
    out += drain(s, 2.5 * 39, 2.5 * 39 + 30.0, dt=0.02)
    played = {f.utterance_id for f in out if f.last}
    assert played | dropped | refused == {f"u{i}" for i in range(40)}
    assert not played & dropped
    assert max(a.lag_s for u, a in admitted.items() if u in played) <= pol.max_lag_s + 1e-9
    tempi = {f.tempo for f in out}
    assert max(tempi) > 1.2 and min(tempi) == 1.0
    first = [f.stamp for f in out]
    assert np.all(np.diff(first) >= 1 / 24.0 - 1e-9)  # one frame at a time, in order


def test_speed_limits_cap_the_tempo_never_below_one() -> None:
    pol = LagPolicy(max_lag_s=10.0, catch_up_lag_s=0.0, max_tempo=1.3)
    # 0.1 rad/frame at 10 fps = 1 rad/s; a 1.1 rad/s limit allows tempo 1.1 only
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.0, policy=pol, speed_limits=np.array([1.1, 5.0]))
    s.admit("slow", 0.0, text_time=-8.0)  # lag ~8 s: tempo target 1.24
    s.push("slow", frames(30, slope=0.1), 0.0)
    s.end("slow", 0.0)
    out = drain(s, 0.0, 10.0)
    assert {round(f.tempo, 6) for f in out} == {1.1}
    speed = np.abs(np.diff([f.positions for f in out], axis=0)).max(axis=0) * FPS
    assert speed[0] <= 1.1 + 1e-9
    # a limit below the motion's own speed: played at 1.0, not slower
    s2 = ReferenceScheduler(FPS, lead=0.1, gap=0.0, policy=pol, speed_limits=np.array([0.5, 0.5]))
    s2.admit("x", 0.0, text_time=-8.0)
    s2.push("x", frames(10, slope=0.1), 0.0)
    s2.end("x", 0.0)
    assert {f.tempo for f in drain(s2, 0.0, 5.0)} == {1.0}


def test_a_chunk_s_tempo_cap_counts_the_frames_of_the_chunk_before_it_still_plays() -> None:
    """A fast chunk (capped at 1.0) followed by a slow one (cap 1.3 on its own): the rest of
    the fast chunk plays at the new tempo, so the cap must include it; the output never exceeds
    the limit."""
    pol = LagPolicy(max_lag_s=10.0, catch_up_lag_s=0.0, max_tempo=1.3)
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.0, policy=pol, speed_limits=np.array([1.0, 5.0]))
    s.admit("x", 0.0, text_time=-9.0)  # tempo target ~1.27
    fast = frames(7, slope=0.1)  # 1 rad/s: at the limit
    slow = fast[-1] + frames(20, slope=0.02)[1:]  # 0.2 rad/s
    for chunk in (fast[:1], fast[1:], slow):  # the warp still holds fast frames at chunk 3
        s.push("x", chunk, 0.0)
    s.end("x", 0.0)
    out = drain(s, 0.0, 10.0)
    speed = np.abs(np.diff([f.positions for f in out], axis=0))[:, 0] * FPS
    assert speed.max() <= 1.0 + 1e-9
    assert max(f.tempo for f in out) > 1.0  # the slow part was still played faster


def test_a_faster_sentence_still_ends_on_its_last_pose_with_consistent_stamps() -> None:
    pol = LagPolicy(max_lag_s=10.0, catch_up_lag_s=0.0, max_tempo=1.3)
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.0, policy=pol)
    adm = s.admit("x", 0.0, text_time=-9.0)  # lag 9.1 s: tempo 1.27
    assert adm.tempo == pytest.approx(1.0 + 0.3 * 9.1 / 10.0)
    q = frames(40)
    s.push("x", q[:15], 0.0)
    s.push("x", q[15:], 0.0)
    s.end("x", 0.0)
    out = drain(s, 0.0, 10.0)
    steps = 39 / adm.tempo  # input intervals / tempo, + the first frame, + the exact last one
    assert len(out) == int(steps) + 2
    np.testing.assert_allclose(out[-1].positions, q[-1])
    np.testing.assert_allclose(np.diff([f.stamp for f in out]), 1 / FPS)
    assert out[-1].last and sum(f.last for f in out) == 1


def test_last_pose_is_where_the_schedule_ends() -> None:
    s = ReferenceScheduler(FPS, lead=0.1, gap=0.3, policy=LagPolicy(max_lag_s=5.0))
    assert s.last_pose() is None
    sentence(s, "a", now=0.0)
    np.testing.assert_allclose(s.last_pose(), frames(40)[-1])
    s.admit("b", 0.5, expected_frames=40)  # no arrival time: tempo 1.0
    s.push("b", frames(10) + 1.0, 0.5)  # open: where it has got to
    np.testing.assert_allclose(s.last_pose(), frames(10)[-1] + 1.0)
    s.end("b", 0.5)
    drain(s, 0.0, 20.0)
    assert s.last_pose() is None  # everything released
