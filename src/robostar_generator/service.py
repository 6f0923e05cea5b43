"""The generator stage as a service: a bounded, ordered sentence queue and one worker.

This is the logic of the generator node without ROS (the node only converts messages).

Queue policy (documented contract, tested):

- sentences are generated strictly in arrival order, one at a time, by one worker thread;
- at most ``queue_size`` sentences wait (the one being generated does not count);
- when the queue is full, the *new* sentence is rejected with a DROPPED event, so nothing
  already accepted is lost and the robot never skips ahead of what it was told;
- empty / whitespace-only text is rejected (FAILED) at once; text longer than ``max_chars``
  is truncated at a word boundary and the event says so;
- an exception inside generation fails that sentence (FAILED event with the reason) and the
  worker goes on with the next one: one bad sentence never stops the stage.
"""

from __future__ import annotations

import collections
import itertools
import queue
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from robostar_core.events import EventState
from robostar_core.interfaces import UtteranceTokens

__all__ = ["GeneratorService", "SentenceRequest"]


@dataclass(frozen=True)
class SentenceRequest:
    utterance_id: str
    text: str
    received: float  # time.monotonic() when accepted [s]
    text_received: float | None = None  # the caller's arrival stamp, copied onto every chunk


StreamFn = Callable[[str], Iterator[UtteranceTokens]]
EventFn = Callable[[EventState, str, str, str], None]  # state, utterance_id, text, detail


class GeneratorService:
    """Queue sentences and stream their token pyramids out, in order.

    Args:
        stream: ``stream(text)`` yields UtteranceTokens chunks (the last one complete).
        on_tokens: called with every chunk (utterance_id and text filled in).
        on_event: called as ``on_event(state, utterance_id, text, detail)``.
        queue_size: sentences allowed to wait.
        max_chars: longer text is truncated at a word boundary.
        id_prefix: utterance ids are ``f"{id_prefix}-{n:04d}"``.
    """

    def __init__(
        self,
        stream: StreamFn,
        *,
        on_tokens: Callable[[UtteranceTokens], None],
        on_event: EventFn,
        queue_size: int = 8,
        max_chars: int = 1000,
        id_prefix: str = "utt",
    ) -> None:
        if queue_size < 1:
            raise ValueError(f"queue_size must be >= 1, got {queue_size}")
        self._stream = stream
        self._on_tokens = on_tokens
        self._on_event = on_event
        self._queue: queue.Queue[SentenceRequest | None] = queue.Queue(maxsize=queue_size)
        self._max_chars = max_chars
        self._ids = (f"{id_prefix}-{n:04d}" for n in itertools.count(1))
        self._worker: threading.Thread | None = None
        self._stop = threading.Event()
        self._submit_lock = threading.Lock()  # full()-check + put are one step
        self.completed: collections.deque[str] = collections.deque(maxlen=100)  # latest ids
        self.n_completed = 0

    def start(self) -> None:
        self._worker = threading.Thread(target=self._run, name="generator-worker", daemon=True)
        self._worker.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Finish the sentence in progress (up to ``timeout``) and stop; queued ones are dropped."""
        with self._submit_lock:
            self._stop.set()
            while True:  # make room for the sentinel
                try:
                    req = self._queue.get_nowait()
                except queue.Empty:
                    break
                if req is not None:
                    self._on_event(EventState.DROPPED, req.utterance_id, req.text, "shutting down")
            self._queue.put(None)
        if self._worker is not None:
            self._worker.join(timeout)

    def pending(self) -> int:
        return self._queue.qsize()

    def submit(self, text: str, *, received: float | None = None) -> str | None:
        """Accept a sentence; returns its utterance id, or None if it was rejected.
        ``received``: when the text arrived on the caller's clock (the node: ROS time [s]),
        carried as ``text_received`` by every chunk (the retargeter's lag counts from it)."""
        uid = next(self._ids)
        clean = " ".join(str(text).split())
        if not clean:
            self._on_event(EventState.FAILED, uid, text, "empty sentence")
            return None
        note = ""
        if len(clean) > self._max_chars:
            cut = clean[: self._max_chars].rsplit(" ", 1)[0] or clean[: self._max_chars]
            note = f"truncated from {len(clean)} to {len(cut)} characters"
            clean = cut
        with self._submit_lock:
            return self._enqueue(uid, clean, note, received)

    def _enqueue(self, uid: str, clean: str, note: str, received: float | None) -> str | None:
        if self._stop.is_set():
            self._on_event(EventState.DROPPED, uid, clean, "shutting down")
            return None
        if self._queue.full():
            self._on_event(
                EventState.DROPPED,
                uid,
                clean,
                f"queue full ({self._queue.maxsize} waiting); sentence rejected",
            )
            return None
        self._on_event(EventState.QUEUED, uid, clean, note)  # before the worker can start it
        self._queue.put_nowait(SentenceRequest(uid, clean, time.monotonic(), received))
        return uid

    def _run(self) -> None:
        while True:
            req = self._queue.get()
            if req is None or self._stop.is_set():
                return
            self._generate(req)

    def _generate(self, req: SentenceRequest) -> None:
        t0 = time.monotonic()
        self._on_event(
            EventState.STARTED, req.utterance_id, req.text, f"waited {t0 - req.received:.3f} s"
        )
        first: float | None = None
        last: UtteranceTokens | None = None
        try:
            for chunk in self._stream(req.text):
                chunk.utterance_id, chunk.text = req.utterance_id, req.text
                chunk.text_received = req.text_received
                if first is None:
                    first = time.monotonic() - t0
                self._on_tokens(chunk)
                last = chunk
            if last is None or not last.complete:
                raise RuntimeError("the generator ended without a complete token pyramid")
        except Exception as e:  # one bad sentence must never stop the stage
            self._on_event(
                EventState.FAILED, req.utterance_id, req.text, f"{type(e).__name__}: {e}"
            )
            return
        total = time.monotonic() - t0
        self.completed.append(req.utterance_id)
        self.n_completed += 1
        self._on_event(
            EventState.FINISHED,
            req.utterance_id,
            req.text,
            f"scales {list(last.scale_lengths)} first_chunk_s {first:.3f} total_s {total:.3f}",
        )
