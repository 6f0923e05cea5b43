"""GeneratorService: ordering, bounded queue policy, bad input, failures isolated."""

from __future__ import annotations

import threading
import time

import numpy as np

from robostar_core.events import EventState
from robostar_core.interfaces import UtteranceTokens
from robostar_generator.service import GeneratorService

VOCAB = {"body": 96, "left_hand": 192, "right_hand": 192}


def pyramid(L: int, available: int | None = None) -> UtteranceTokens:
    lens = tuple(max(1, -(-L // d)) for d in (8, 4, 2, 1))
    avail = L if available is None else available
    n = sum(lens[:-1]) + avail
    return UtteranceTokens(
        (8, 4, 2, 1), lens, {p: np.zeros(n, np.int64) for p in VOCAB}, VOCAB, finest_available=avail
    )


class Recorder:
    def __init__(self) -> None:
        self.events: list[tuple[EventState, str, str, str]] = []
        self.tokens: list[UtteranceTokens] = []
        self.lock = threading.Lock()

    def on_event(self, state: EventState, uid: str, text: str, detail: str) -> None:
        with self.lock:
            self.events.append((state, uid, text, detail))

    def on_tokens(self, t: UtteranceTokens) -> None:
        with self.lock:
            self.tokens.append(t)

    def states(self, state: EventState) -> list[str]:
        return [e[2] for e in self.events if e[0] == state]


def wait_for(cond, timeout: float = 5.0) -> None:
    t_end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < t_end, "timed out"
        time.sleep(0.01)


def test_sentences_are_generated_in_order_with_streamed_chunks() -> None:
    rec = Recorder()

    def stream(text: str):
        L = len(text.split()) * 3
        yield pyramid(L, available=L // 2)
        yield pyramid(L)

    svc = GeneratorService(stream, on_tokens=rec.on_tokens, on_event=rec.on_event)
    svc.start()
    texts = ["one two", "three four five", "six"]
    ids = [svc.submit(t, received=100.0 + k) for k, t in enumerate(texts)]
    wait_for(lambda: len(rec.states(EventState.FINISHED)) == 3)
    svc.stop()
    assert rec.states(EventState.FINISHED) == texts
    assert [t.utterance_id for t in rec.tokens] == [i for i in ids for _ in range(2)]
    assert [t.complete for t in rec.tokens] == [False, True] * 3
    # every chunk carries its text's arrival (the retargeter's lag counts from it)
    assert [t.text_received for t in rec.tokens] == [100.0, 100.0, 101.0, 101.0, 102.0, 102.0]


def test_full_queue_rejects_the_new_sentence_and_keeps_the_queued_ones() -> None:
    rec = Recorder()
    gate = threading.Event()

    def stream(text: str):
        gate.wait(5)
        yield pyramid(4)

    svc = GeneratorService(stream, on_tokens=rec.on_tokens, on_event=rec.on_event, queue_size=2)
    svc.start()
    svc.submit("a")  # taken by the worker, blocks on the gate
    wait_for(lambda: rec.states(EventState.STARTED) == ["a"])
    assert svc.submit("b") and svc.submit("c")
    assert svc.submit("d") is None  # queue full: rejected
    gate.set()
    wait_for(lambda: len(rec.states(EventState.FINISHED)) == 3)
    svc.stop()
    assert rec.states(EventState.FINISHED) == ["a", "b", "c"]
    assert rec.states(EventState.DROPPED) == ["d"]


def test_empty_and_huge_text() -> None:
    rec = Recorder()
    svc = GeneratorService(
        lambda t: iter([pyramid(4)]), on_tokens=rec.on_tokens, on_event=rec.on_event, max_chars=20
    )
    svc.start()
    assert svc.submit("   \n\t ") is None
    assert rec.events[0][0] == EventState.FAILED and "empty" in rec.events[0][3]
    svc.submit("word " * 100)
    wait_for(lambda: rec.states(EventState.FINISHED))
    svc.stop()
    queued = next(e for e in rec.events if e[0] == EventState.QUEUED)
    assert len(queued[2]) <= 20 and queued[2].endswith("word")
    assert "truncated from 499" in queued[3]


def test_a_failing_sentence_does_not_stop_the_stage() -> None:
    rec = Recorder()

    def stream(text: str):
        if text == "bad":
            raise ValueError("no tokens for you")
        yield pyramid(4)

    svc = GeneratorService(stream, on_tokens=rec.on_tokens, on_event=rec.on_event)
    svc.start()
    for t in ("bad", "good"):
        svc.submit(t)
    wait_for(lambda: rec.states(EventState.FINISHED) == ["good"])
    svc.stop()
    failed = [e for e in rec.events if e[0] == EventState.FAILED]
    assert failed[0][2] == "bad" and "no tokens for you" in failed[0][3]


def test_incomplete_stream_is_a_failure() -> None:
    rec = Recorder()
    svc = GeneratorService(
        lambda t: iter([pyramid(8, 3)]), on_tokens=rec.on_tokens, on_event=rec.on_event
    )
    svc.start()
    svc.submit("x")
    wait_for(lambda: rec.states(EventState.FAILED))
    svc.stop()
    assert "without a complete" in rec.events[-1][3]


def test_completed_history_is_bounded() -> None:
    """A long-running node keeps the latest 100 ids and a count, not every id ever."""

    def stream(text: str):
        yield pyramid(2)

    svc = GeneratorService(stream, on_tokens=lambda c: None, on_event=lambda *a: None)
    svc.start()
    accepted = []
    for i in range(250):
        while (uid := svc.submit(f"s{i}")) is None:  # queue full: DROPPED, try again
            time.sleep(0.001)
        accepted.append(uid)
    t_end = time.monotonic() + 10
    while svc.n_completed < 250 and time.monotonic() < t_end:
        time.sleep(0.01)
    svc.stop()
    assert svc.n_completed == 250 and len(svc.completed) == 100
    assert list(svc.completed) == accepted[-100:]
