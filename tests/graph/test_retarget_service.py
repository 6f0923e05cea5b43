"""RetargetService: streaming decode -> retarget -> schedule, events, failures isolated.

The decoder and retargeter here are test fakes (deterministic, tiny); the real ones are
exercised by the tokenizer/retarget tests and the end-to-end graph test.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from robostar_core.interfaces import UtteranceTokens
from robostar_retarget.schedule import ReferenceScheduler
from robostar_retarget.service import RetargetService

VOCAB = {"body": 96, "left_hand": 192, "right_hand": 192}
FPT = 4  # frames per token


class FakeDecoder:
    """Each token t decodes to 4 frames of value t; one token of lookahead."""

    def __init__(self) -> None:
        self.tokens: list[int] = []
        self.emitted = 0

    def _frames(self, upto: int) -> np.ndarray:
        vals = np.repeat(np.array(self.tokens[self.emitted : upto], np.float32), FPT)
        self.emitted = upto
        return np.tile(vals[:, None], (1, 133))

    def push(self, tokens):
        self.tokens += [int(t) for t in tokens["body"]]
        return self._frames(max(self.emitted, len(self.tokens) - 1))

    def finish(self):
        return self._frames(len(self.tokens))


def chunks(uid: str, finest: list[int], cuts: list[int]):
    L = len(finest)
    lens = tuple(max(1, -(-L // d)) for d in (8, 4, 2, 1))
    coarse = [0] * sum(lens[:-1])
    for n in cuts:
        toks = np.array(coarse + finest[:n], np.int64)
        yield UtteranceTokens(
            (8, 4, 2, 1),
            lens,
            {p: toks for p in VOCAB},
            VOCAB,
            finest_available=n,
            utterance_id=uid,
            text=uid,
            motion_fps=240.0,
        )


def run_until(svc: RetargetService, n_frames: int, timeout: float = 5.0):
    out, t_end = [], time.monotonic() + timeout
    while len(out) < n_frames and time.monotonic() < t_end:
        out += svc.tick()
        time.sleep(0.002)
    return out


def make(
    events: list,
    decoded: list,
    fail_on: float | None = None,
    *,
    scheduler: ReferenceScheduler | None = None,
    **service: object,
) -> RetargetService:
    """A service over the fake decoder and a fake retargeter (0.01 x the first two channels)."""

    def retarget(motion, first: bool) -> np.ndarray:
        if fail_on is not None and np.any(motion.data[:, 0] == fail_on):
            raise ValueError("unreachable target")
        return motion.data[:, :2].astype(np.float64) * 0.01

    svc = RetargetService(
        retarget=retarget,
        decoder_factory=FakeDecoder,
        scheduler=scheduler or ReferenceScheduler(240.0, lead=0.0, gap=0.0),
        on_event=lambda *e: events.append(e),
        on_decoded=decoded.append,
        **service,
    )
    svc.start()
    return svc


def wait_for(pred, timeout: float = 5.0) -> bool:
    t_end = time.monotonic() + timeout
    while not pred() and time.monotonic() < t_end:
        time.sleep(0.01)
    return pred()


def test_streamed_chunks_are_decoded_incrementally_and_in_order() -> None:
    events, decoded = [], []
    svc = make(events, decoded)
    finest = [3, 1, 4, 1, 5, 9, 2, 6]
    for c in chunks("u1", finest, [2, 5, 8]):
        svc.submit_tokens(c)
    out = run_until(svc, 32)
    svc.stop()
    got = [round(f.positions[0] * 100) for f in out]
    assert got == [t for t in finest for _ in range(FPT)]
    assert out[-1].last and not any(f.last for f in out[:-1])
    assert [e[0] for e in events] == [1, 2]  # STARTED, FINISHED
    assert "32 frames streamed at tempo 1.00" in events[1][-1]
    assert "stall" in events[1][-1]  # how long the motion waited for late frames, if it did
    assert decoded[0].data.shape == (32, 133)


def test_a_complete_message_longer_than_its_chunks_announced_plays_whole() -> None:
    """The sign check may lengthen the finest scale after the chunks sent: the tokens sent stay
    the prefix and the complete message's tokens are all played."""
    events, decoded = [], []
    svc = make(events, decoded)
    first = [3, 1, 4, 1, 5, 9]
    amended = [3, 1, 4, 1, 7, 7, 7, 5, 9]  # three tokens put in after the 4 sent
    svc.submit_tokens(next(chunks("u1", first, [4])))
    svc.submit_tokens(next(chunks("u1", amended, [len(amended)])))
    out = run_until(svc, len(amended) * FPT)
    svc.stop()
    assert [round(f.positions[0] * 100) for f in out] == [t for t in amended for _ in range(FPT)]
    assert out[-1].last and [e[0] for e in events] == [1, 2]
    assert decoded[0].data.shape == (len(amended) * FPT, 133)


def test_duplicate_or_stale_chunks_are_ignored() -> None:
    events, decoded = [], []
    svc = make(events, decoded)
    cs = list(chunks("u1", [1, 2, 3, 4], [2, 4]))
    for c in [cs[0], cs[0], cs[1], cs[1]]:
        svc.submit_tokens(c)
    out = run_until(svc, 16)
    time.sleep(0.05)
    out += svc.tick()
    svc.stop()
    assert len(out) == 16


def test_a_failing_utterance_does_not_block_the_next() -> None:
    events, decoded = [], []
    svc = make(events, decoded, fail_on=7.0)
    for c in chunks("bad", [7, 7], [2]):
        svc.submit_tokens(c)
    for c in chunks("good", [2, 3], [2]):
        svc.submit_tokens(c)
    out = run_until(svc, 8)
    svc.stop()
    assert {f.utterance_id for f in out} == {"good"}
    failed = [e for e in events if e[0] == 3]
    assert failed and failed[0][1] == "bad" and "unreachable" in failed[0][3]
    assert not any(e[0] == 2 and e[1] == "bad" for e in events)


def test_motion_clip_at_other_fps_is_resampled_to_the_reference_rate() -> None:
    events, decoded = [], []
    svc = make(events, decoded)
    data = np.tile(np.linspace(0, 1, 120, dtype=np.float32)[:, None], (1, 133))
    svc.submit_motion("clip", "clip", data, fps=120.0)  # 1 s at 120 fps -> 240 frames
    out = run_until(svc, 239)
    svc.stop()
    assert 238 <= len(out) <= 241
    assert np.all(np.diff([f.positions[0] for f in out]) >= -1e-9)


def test_retarget_package_import_does_not_import_torch() -> None:
    code = (
        "import sys, robostar_retarget.service, robostar_retarget.schedule;"
        "print('torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_sentence_that_would_overflow_the_buffer_is_refused_before_it_starts() -> None:
    """Streamed tokens announce the sentence's length: it is scheduled whole or not at all."""
    events, decoded = [], []
    svc = make(
        events, decoded, scheduler=ReferenceScheduler(240.0, lead=60.0, gap=0.0, max_frames=40)
    )
    for c in chunks("first", [1] * 8, [2, 8]):  # 32 frames, held back by the 60 s lead
        svc.submit_tokens(c)
    # 16 more frames (48 > 40): its first chunks alone would fit, so without the length
    # announced up front the robot would start the sentence and stop half-way through
    for c in chunks("second", [2] * 4, [2, 3, 4]):
        svc.submit_tokens(c)
    wait_for(lambda: any(e[0] == 3 for e in events))
    svc.stop()
    states = [(e[0], e[1]) for e in events]
    assert (3, "second") in states and (1, "second") not in states  # FAILED, never STARTED
    assert "refused before any frame" in next(e[3] for e in events if e[1] == "second")
    queued = {f.utterance_id for f in svc.scheduler._queue}
    assert queued == {"first"} and svc.scheduler.buffered == 32


class FakeClock:
    """The service's clock [s], moved by the test."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_a_sentence_whose_tokens_stop_short_is_failed_and_frees_its_buffer() -> None:
    """The generator dies (or the final chunk is lost) mid-sentence: the sentence is failed
    with the reason after token_timeout, its frames so far still play, the frames it reserved
    are released, late chunks of it are ignored and the next sentence is signed whole."""
    events, decoded = [], []
    clock = FakeClock()
    svc = make(
        events, decoded, scheduler=ReferenceScheduler(240.0, lead=0.0, gap=0.0, max_frames=40),
        clock=clock, token_timeout=0.4,
    )  # fmt: skip
    cut = list(chunks("cut", [5] * 8, [3, 8]))  # 32 frames reserved; only the first chunk
    svc.submit_tokens(cut[0])
    assert wait_for(lambda: any(e[0] == 1 for e in events))  # STARTED: 8 frames final
    clock.t = 0.3  # silent for less than the timeout: still open
    time.sleep(0.3)
    assert not any(e[0] == 3 for e in events)
    clock.t = 0.5
    assert wait_for(lambda: any(e[0] == 3 for e in events))
    failed = next(e for e in events if e[0] == 3)
    assert failed[1] == "cut" and "no tokens for 0.5 s" in failed[3]
    svc.submit_tokens(cut[1])  # arrives too late: ignored
    # 32 frames: fits only because the stalled sentence's reservation (32) was released
    for c in chunks("next", [2] * 8, [4, 8]):
        svc.submit_tokens(c)
    assert wait_for(lambda: any(e[0] == 1 and e[1] == "next" for e in events))
    clock.t = 10.0
    out = run_until(svc, 8 + 32)
    svc.stop()
    by_uid = [(f.utterance_id, round(f.positions[0] * 100)) for f in out]
    assert by_uid == [("cut", 5)] * 8 + [("next", 2)] * 32  # what was scheduled still played
    assert [(e[0], e[1]) for e in events if e[0] != 1] == [(3, "cut"), (2, "next")]
    assert [d.utterance_id for d in decoded] == ["next"]


def test_a_slow_stream_within_the_timeout_is_signed_whole() -> None:
    events = []
    clock = FakeClock()
    svc = make(events, [], clock=clock, token_timeout=0.4)
    for i, c in enumerate(chunks("slow", [1, 2, 3, 4, 5, 6], [1, 2, 3, 4, 5, 6])):
        clock.t = 0.3 * i  # 1.5 s in all, never 0.4 s without a chunk
        svc.submit_tokens(c)
        time.sleep(0.15)  # the worker idles between chunks
    clock.t = 10.0
    out = run_until(svc, 24)
    svc.stop()
    assert [round(f.positions[0] * 100) for f in out] == [t for t in range(1, 7) for _ in range(4)]
    assert [e[0] for e in events] == [1, 2]


def test_recent_ids_forget_the_oldest_beyond_their_bound() -> None:
    from robostar_retarget.service import RecentIds

    ids = RecentIds(maxlen=3)
    for uid in ("a", "b", "a", "c", "d"):  # "a" again: not a second entry
        ids.add(uid)
    assert len(ids) == 3
    assert "a" not in ids and all(u in ids for u in ("b", "c", "d"))


def test_a_late_chunk_of_a_failed_sentence_stays_ignored() -> None:
    events, decoded = [], []
    svc = make(events, decoded, fail_on=7.0)
    bad = list(chunks("bad", [7, 7, 7, 7], [2, 4]))
    svc.submit_tokens(bad[0])
    assert wait_for(lambda: any(e[0] == 3 for e in events))
    svc.submit_tokens(bad[1])
    for c in chunks("good", [2, 3], [2]):
        svc.submit_tokens(c)
    out = run_until(svc, 8)
    svc.stop()
    assert {f.utterance_id for f in out} == {"good"}
    assert [e[1] for e in events if e[0] == 3] == ["bad"]  # failed once, not again


def test_the_lag_policy_drops_with_an_event_and_a_reason() -> None:
    """A sentence whose text arrived long ago is DROPPED (not FAILED) naming its lag; with
    drop=oldest a waiting clip gives way to a newer one, which takes its place and FINISHES."""
    from robostar_retarget.lag import LagPolicy

    events, decoded = [], []
    pol = LagPolicy(max_lag_s=0.55, catch_up_lag_s=0.5, drop="oldest")
    svc = make(events, decoded, scheduler=ReferenceScheduler(100.0, lead=0.1, gap=0.0, policy=pol))
    stale = next(chunks("stale", [1, 2, 3], [3]))
    stale.text_received = time.monotonic() - 100.0  # the generator heard it 100 s ago
    svc.submit_tokens(stale)
    clip = np.ones((30, 133), np.float32)
    for uid in ("a", "b", "c"):  # 0.3 s each: c would start 0.7 s after its text
        svc.submit_motion(uid, uid, clip, 100.0)
    out = run_until(svc, 60, timeout=2.0)  # a and c play; b's frames never do
    time.sleep(0.2)
    out += svc.tick()
    svc.stop()
    played = [f.utterance_id for f in out]
    assert set(played) == {"a", "c"} and played.count("a") == 30
    assert played.count("c") < 30  # admitted by a drop: behind the speaker, so played faster
    by = {}
    for state, uid, _text, detail in events:
        by.setdefault(uid, []).append((state, detail))
    assert [s for s, _ in by["stale"]] == [4]  # DROPPED, never STARTED
    assert "lag 100." in by["stale"][0][1] and "max_lag_s 0.55" in by["stale"][0][1]
    assert [s for s, _ in by["a"]] == [1, 2]
    assert [s for s, _ in by["b"]] == [1, 4]  # scheduled, then dropped for c
    assert "drop=oldest" in by["b"][1][1]
    assert [s for s, _ in by["c"]] == [1, 2]
    assert "after its text; tempo" in by["c"][0][1] and "at tempo" in by["c"][1][1]


def test_the_first_frames_are_retargeted_and_scheduled_before_the_rest() -> None:
    """The first reference need not wait for the whole first chunk to be retargeted."""
    sizes: list[tuple[int, bool]] = []
    events: list = []
    svc = RetargetService(
        retarget=lambda m, first: sizes.append((len(m.data), first)) or m.data[:, :2] * 0.01,
        decoder_factory=FakeDecoder,
        scheduler=ReferenceScheduler(240.0, lead=0.0, gap=0.0),
        on_event=lambda *e: events.append(e),
        first_frames=4,
    )
    svc.start()
    for c in chunks("u1", [3, 1, 4, 1, 5, 9], [6]):
        svc.submit_tokens(c)
    out = run_until(svc, 24)
    svc.stop()
    assert sizes[0] == (4, True) and all(not first for _, first in sizes[1:])
    assert sum(n for n, _ in sizes) == 24 and len(out) == 24
    want = [t for t in [3, 1, 4, 1, 5, 9] for _ in range(4)]
    assert [round(f.positions[0] * 100) for f in out] == want
    assert "first 4 frames scheduled" in events[0][3]


def test_on_scheduled_fires_when_frames_are_scheduled_and_they_are_due_at_once() -> None:
    """The node's wake-up: the worker calls on_scheduled after each scheduled batch; with a
    start delay below the lead the first frames are already due when it fires (no tick to wait
    for), and every frame is handed out exactly once."""
    events, decoded, due_at_wake = [], [], []
    svc: RetargetService | None = None

    def woke() -> None:
        due_at_wake.append(svc.tick())

    sched = ReferenceScheduler(240.0, lead=0.1, start_delay=0.01, gap=0.0)
    svc = make(events, decoded, scheduler=sched, on_scheduled=woke)
    finest = [3, 1, 4, 1, 5, 9, 2, 6]
    for c in chunks("u1", finest, [4, 8]):
        svc.submit_tokens(c)
    assert wait_for(lambda: any(e[0] == 1 for e in events))  # STARTED
    first_batch = due_at_wake[0]
    assert len(first_batch) > 0 and first_batch[0].index == 0
    assert wait_for(lambda: len(decoded) == 1)  # the worker has scheduled the whole pyramid
    out = [f for batch in due_at_wake for f in batch]
    out += run_until(svc, 32 - len(out))
    svc.stop()
    out += svc.tick()
    assert [f.index for f in out] == list(range(32))
    assert out[-1].last
