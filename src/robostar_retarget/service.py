"""The retarget stage as a service: tokens or motion in, a stamped joint-reference stream out.

The logic of the retarget node without ROS (the node converts messages and runs a timer):

- token pyramids (possibly streamed in chunks) are decoded incrementally: every finest-scale
  token prefix goes through a streaming decoder, and only frames that are *final* (outside
  the decoder's receptive-field lookahead) are retargeted and scheduled, so the robot can
  start before the sentence has been generated completely;
- words the generator marked for fingerspelling (``UtteranceTokens.spelled``) are spliced
  into the decoded motion as it streams (:class:`~robostar_core.motion.fingerspelling.
  StreamSplicer`: ASL letter handshapes, transitions in and out at a quiet frame);
- a 133-D motion clip (e.g. a dataset clip) is retargeted and scheduled whole;
- frames at another fps are resampled to the reference rate first;
- all work runs on one worker thread; :meth:`tick` (the node's timer) returns the frames due.

Events: STARTED when the first frame of an utterance is scheduled, FINISHED when its last
frame is handed out by :meth:`tick`, FAILED with the reason when decoding or retargeting
raises, or when a token utterance stops short of its complete pyramid for ``token_timeout``
seconds (its generator died, or its last chunk was lost): the frames already scheduled play
out, its reserved buffer is released, and the stage goes on with the next utterance.
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from robostar_core.events import EventState
from robostar_core.interfaces import UtteranceTokens
from robostar_core.motion import Motion
from robostar_core.motion.fingerspelling import Fingerspeller, StreamSplicer
from robostar_core.motion.resample import resample
from robostar_retarget.schedule import (
    LagDropError,
    ReferenceFrame,
    ReferenceScheduler,
    ScheduleError,
)

__all__ = ["DecodedMotion", "RecentIds", "RetargetService", "StreamDecoder"]


class RecentIds:
    """A set of the last ``maxlen`` ids added (the oldest forgotten first): bounded memory for
    a node that runs for days."""

    def __init__(self, maxlen: int = 1024) -> None:
        self._order: deque[str] = deque()
        self._ids: set[str] = set()
        self.maxlen = int(maxlen)

    def add(self, uid: str) -> None:
        if uid in self._ids:
            return
        self._order.append(uid)
        self._ids.add(uid)
        while len(self._order) > self.maxlen:
            self._ids.discard(self._order.popleft())

    def __contains__(self, uid: object) -> bool:
        return uid in self._ids

    def __len__(self) -> int:
        return len(self._ids)


class _SplicingDecoder:
    """A token decoder whose frames pass through a fingerspelling splicer."""

    def __init__(self, inner: StreamDecoder, splicer: StreamSplicer) -> None:
        self.inner, self.splicer = inner, splicer

    def push(self, tokens: dict[str, np.ndarray]) -> np.ndarray:
        return self.splicer.push(self.inner.push(tokens))

    def finish(self) -> np.ndarray:
        return np.concatenate([self.splicer.push(self.inner.finish()), self.splicer.finish()])

    @property
    def spelled(self) -> tuple[tuple[str, int, int], ...]:
        """(word, first frame, end frame) of each word spliced so far, in the output frames."""
        return tuple((w.word, s, s + len(w.data)) for w, s in self.splicer.placed)


class StreamDecoder(Protocol):
    """What the service needs from a streaming token decoder (one per utterance)."""

    def push(self, tokens: dict[str, np.ndarray]) -> np.ndarray:
        """Feed new finest-scale tokens {part: (n,)}; returns newly final frames (k, 133)."""
        ...

    def finish(self) -> np.ndarray:
        """No more tokens: returns the remaining frames (k, 133)."""
        ...


@dataclass
class DecodedMotion:
    """The whole motion an utterance decoded to (published for recording/inspection)."""

    utterance_id: str
    text: str
    data: np.ndarray  # (T, 133) [rad]
    fps: float
    spelled: tuple[tuple[str, int, int], ...] = ()  # fingerspelled (word, first, end frame)


@dataclass
class _Utterance:
    uid: str
    text: str
    fps: float
    decoder: StreamDecoder | None = None
    fed: int = 0  # finest-scale tokens pushed into the decoder
    frames: list[np.ndarray] = field(default_factory=list)  # decoded (k, 133) chunks
    done: bool = False
    expected: int | None = None  # whole length [frames at fps] when known at the start
    heard: float = 0.0  # when its newest chunk was received [s, service clock]
    text_time: float | None = None  # when its text arrived [s, service clock]


class RetargetService:
    """Decode, retarget and schedule utterances.

    Args:
        retarget: ``retarget(motion, first)`` -> (T, n) joint positions [rad] for a chunk of
            frames at the reference fps; ``first`` is True for an utterance's first chunk
            (the retargeter may blend from its previous solution). Called on the worker.
        decoder_factory: makes a fresh :class:`StreamDecoder` per token utterance.
        scheduler: the reference scheduler (its fps is the reference rate).
        on_event: ``on_event(state, utterance_id, text, detail)``.
        on_decoded: called with the complete decoded motion of each token utterance.
        clock: time source [s] shared with :meth:`tick`.
        speller: fingerspells the words an utterance marks (default: the shipped ASL
            alphabet at 4 letters/s).
        token_timeout: an open token utterance that has received no chunk for this long [s]
            while the service is idle is failed (``inf`` = wait for ever).
        first_frames: an utterance's first this many frames are retargeted and scheduled on
            their own before the rest of its first chunk, so its first reference goes out
            sooner (0 = the whole chunk at once).
        on_scheduled: called on the worker after each batch of frames is scheduled, so the
            node can hand out what is already due at once instead of at its next timer tick
            (it must only wake the node's own thread: :meth:`tick` stays the one reader).
    """

    def __init__(
        self,
        *,
        retarget: Callable[[Motion, bool], np.ndarray],
        decoder_factory: Callable[[], StreamDecoder] | None,
        scheduler: ReferenceScheduler,
        on_event: Callable[[int, str, str, str], None],
        on_decoded: Callable[[DecodedMotion], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        speller: Fingerspeller | None = None,
        token_timeout: float = 10.0,
        first_frames: int = 4,
        on_scheduled: Callable[[], None] | None = None,
    ) -> None:
        if not token_timeout > 0:
            raise ValueError(f"token_timeout must be > 0 [s], got {token_timeout}")
        self.token_timeout = float(token_timeout)
        self.first_frames = max(0, int(first_frames))
        self._retarget = retarget
        self.speller = speller if speller is not None else Fingerspeller()
        self._decoder_factory = decoder_factory
        self.scheduler = scheduler
        self._on_event = on_event
        self._on_decoded = on_decoded
        self._on_scheduled = on_scheduled
        self._clock = clock
        self._lock = threading.Lock()
        self._work: queue.Queue[tuple | None] = queue.Queue()
        self._utts: dict[str, _Utterance] = {}
        # ids of failed and of finished utterances, so a late or duplicate chunk never
        # replays one and a failed one's remaining frames report no FINISHED
        self._failed = RecentIds()
        self._closed = RecentIds()
        self._worker: threading.Thread | None = None
        self._texts: dict[str, str] = {}  # scheduled, not finished: uid -> text (DROPPED events)
        self._tempi: dict[str, tuple[float, float]] = {}  # uid -> (min, max) tempo released

    # -- lifecycle (as GeneratorService: construct, start(), stop()) -------------------------
    def start(self) -> None:
        """Start the worker thread that decodes and retargets what is submitted."""
        self._worker = threading.Thread(target=self._run, name="retarget-worker", daemon=True)
        self._worker.start()

    # -- inputs (any thread) ---------------------------------------------------------------
    def submit_tokens(self, pyr: UtteranceTokens) -> None:
        """Queue a SignTokens chunk (its ``text_received``, on this service's clock, starts the
        lag; without it the lag counts from when the first chunk was heard)."""
        self._work.put(("tokens", pyr, self._clock()))

    def submit_motion(self, uid: str, text: str, data: np.ndarray, fps: float) -> None:
        """Queue a whole clip (its lag counts from now)."""
        self._work.put(
            ("motion", uid, text, np.asarray(data, np.float32), float(fps), self._clock())
        )

    def idle(self) -> bool:
        """True when no work is queued or running and nothing is left to publish."""
        with self._lock:
            return self._work.unfinished_tasks == 0 and self.scheduler.buffered == 0

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the worker after the work queued before this call (up to ``timeout``)."""
        self._work.put(None)
        if self._worker is not None:
            self._worker.join(timeout)

    # -- output (the node's timer) -----------------------------------------------------------
    def tick(self) -> list[ReferenceFrame]:
        with self._lock:
            frames = self.scheduler.due(self._clock())
        for f in frames:
            lo, hi = self._tempi.get(f.utterance_id, (f.tempo, f.tempo))
            self._tempi[f.utterance_id] = (min(lo, f.tempo), max(hi, f.tempo))
            if f.last:
                lo, hi = self._tempi.pop(f.utterance_id)
                self._texts.pop(f.utterance_id, None)
                if f.utterance_id not in self._failed:
                    tempo = f"{lo:.2f}" if hi - lo < 5e-3 else f"{lo:.2f}-{hi:.2f}"
                    stalled = (
                        f"; stalled {f.stall_s:.2f} s in {f.stalls} place(s) (frames late)"
                        if f.stalls
                        else "; no stall"
                    )
                    self._on_event(
                        EventState.FINISHED,
                        f.utterance_id,
                        "",
                        f"{f.index + 1} frames streamed at tempo {tempo}{stalled}",
                    )
        return frames

    # -- worker ------------------------------------------------------------------------------
    def _run(self) -> None:
        while True:
            try:
                item = self._work.get(timeout=min(1.0, self.token_timeout / 4))
            except queue.Empty:
                # idle: every chunk received so far has been processed, so an open utterance
                # whose newest chunk is older than the timeout will get no more
                self._expire_stalled()
                continue
            try:
                if item is None:
                    return
                if item[0] == "tokens":
                    self._tokens(*item[1:])
                else:
                    self._motion(*item[1:])
            finally:
                self._work.task_done()

    def _expire_stalled(self) -> None:
        now = self._clock()
        for utt in [u for u in self._utts.values() if not u.done]:
            silent = now - utt.heard
            if silent > self.token_timeout:
                scheduled = sum(len(f) for f in utt.frames)
                self._fail(
                    utt.uid,
                    utt.text,
                    TimeoutError(
                        f"no tokens for {silent:.1f} s before the pyramid was complete (the "
                        f"generator stopped or its last chunks were lost); the {scheduled} "
                        "frames decoded so far still play"
                    ),
                )

    def _drop(self, uid: str, text: str, err: LagDropError) -> None:
        """The lag policy refused the utterance before any of it was scheduled."""
        self._failed.add(uid)
        self._utts.pop(uid, None)
        self._on_event(EventState.DROPPED, uid, text, f"lag {err.lag_s:.2f} s: {err}")

    def _fail(self, uid: str, text: str, err: Exception) -> None:
        self._failed.add(uid)
        self._utts.pop(uid, None)
        with self._lock, contextlib.suppress(ScheduleError):  # scheduled frames still play
            self.scheduler.end(uid, self._clock())
        self._on_event(EventState.FAILED, uid, text, f"{type(err).__name__}: {err}")

    def _schedule(self, utt: _Utterance, frames: np.ndarray) -> None:
        if len(frames) == 0:
            return
        k = self.first_frames
        same_rate = abs(utt.fps - self.scheduler.fps) < 1e-6  # no resampling seam
        if not utt.frames and 0 < k < len(frames) and same_rate:
            self._schedule(utt, frames[:k])  # the first reference need not wait for the rest
            frames = frames[k:]
        motion = Motion(np.asarray(frames, np.float32), fps=utt.fps, text=utt.text)
        if abs(utt.fps - self.scheduler.fps) > 1e-6:
            motion = resample(motion, self.scheduler.fps)
        first = not utt.frames
        utt.frames.append(np.asarray(frames, np.float32))
        admission = None
        if first:  # admitted before it is retargeted: it blends from what the schedule keeps
            with self._lock:  # the whole sentence must fit, or none of it is scheduled
                admission = self.scheduler.admit(
                    utt.uid,
                    self._clock(),
                    expected_frames=self._expected(utt),
                    text_time=utt.text_time,
                )
        q = self._retarget(motion, first)
        with self._lock:
            self.scheduler.push(utt.uid, q, self._clock())
        if self._on_scheduled is not None:
            self._on_scheduled()
        if admission is not None:
            for d in admission.dropped:
                self._failed.add(d.utterance_id)  # its frames are gone: no FINISHED
                lag = f"lag {d.lag_s:.2f} s"
                self._on_event(
                    EventState.DROPPED, d.utterance_id, self._texts.pop(d.utterance_id, ""),
                    f"{lag}: {d.reason}",
                )  # fmt: skip
            self._texts[utt.uid] = utt.text
            while len(self._texts) > 1024:
                self._texts.pop(next(iter(self._texts)))
            lag = ""
            if admission.lag_s is not None:
                lag = f"; starts {admission.lag_s:.2f} s after its text"
            self._on_event(
                EventState.STARTED,
                utt.uid,
                utt.text,
                f"first {len(q)} frames scheduled{lag}; tempo {admission.tempo:.2f}",
            )

    def _expected(self, utt: _Utterance) -> int | None:
        """The utterance's whole length in the scheduler's frames (resampling may add one)."""
        if utt.expected is None:
            return None
        ratio = self.scheduler.fps / utt.fps
        return utt.expected if abs(ratio - 1.0) < 1e-9 else int(np.ceil(utt.expected * ratio)) + 1

    def _tokens(self, pyr: UtteranceTokens, heard: float) -> None:
        uid = pyr.utterance_id
        if uid in self._failed or uid in self._closed:
            return
        utt = self._utts.get(uid)
        try:
            if utt is None:
                if self._decoder_factory is None:
                    raise RuntimeError("no token decoder configured (tokenizer checkpoint)")
                decoder = self._decoder_factory()
                utt = _Utterance(uid, pyr.text, pyr.motion_fps, decoder)
                utt.expected = int(pyr.finest_length) * int(pyr.frames_per_token)
                if pyr.spelled:
                    fps = float(pyr.motion_fps)
                    splicer = StreamSplicer(pyr.spelled, fps=fps, speller=self.speller)
                    utt.decoder = _SplicingDecoder(decoder, splicer)
                    utt.expected += sum(self.speller.max_frames(w, fps=fps) for w, _ in pyr.spelled)
                self._utts[uid] = utt
            if utt.done:
                return
            utt.heard = max(utt.heard, heard)
            if utt.text_time is None or pyr.text_received:
                utt.text_time = pyr.text_received or utt.text_time or heard
            finest = pyr.finest()
            n = int(pyr.finest_available)
            if n > utt.fed:
                new = {p: finest[p][utt.fed : n] for p in finest}
                self._schedule(utt, utt.decoder.push(new))
                utt.fed = n
            if pyr.complete:
                self._schedule(utt, utt.decoder.finish())
                self._close(utt)
        except LagDropError as e:
            self._drop(uid, pyr.text, e)
        except Exception as e:
            self._fail(uid, pyr.text, e)

    def _motion(self, uid: str, text: str, data: np.ndarray, fps: float, heard: float) -> None:
        utt = _Utterance(uid, text, fps, expected=len(data), text_time=heard)
        try:
            self._schedule(utt, data)
            self._close(utt, decoded=False)
        except LagDropError as e:
            self._drop(uid, text, e)
        except Exception as e:
            self._fail(uid, text, e)

    def _close(self, utt: _Utterance, *, decoded: bool = True) -> None:
        utt.done = True
        self._closed.add(utt.uid)
        with self._lock:
            self.scheduler.end(utt.uid, self._clock())
        self._utts.pop(utt.uid, None)
        if decoded and self._on_decoded is not None and utt.frames:
            data = np.concatenate(utt.frames)
            spelled = getattr(utt.decoder, "spelled", ())  # a plain decoder spells nothing
            self._on_decoded(DecodedMotion(utt.uid, utt.text, data, utt.fps, spelled))
