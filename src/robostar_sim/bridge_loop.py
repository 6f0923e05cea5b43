"""`BridgeLoop`: runs a :class:`G1Bridge` at its control rate against the robot's DDS topics.

Each tick: take the newest `rt/lowstate`, :meth:`G1Bridge.step`, and (armed only) write the
command to `rt/arm_sdk` or `rt/lowcmd`. In dry run no command writer is created at all, so nothing
can reach the robot. Runs in a background thread (`start` / `stop`) or in the caller's (`run`).
An exception inside a tick latches the bridge's e-stop (damping commands keep flowing) and is kept
in :attr:`BridgeLoop.error`.

Before the first state is taken, and every ``type_check_every`` ticks after, a
:class:`~robostar_sim.dds.PeerTypeGuard` looks at what discovery found on the robot topics: a peer
whose type information differs from ours (another Cyclone DDS version, another IDL) is refused.
Before the first state that means nothing is ever sent (the bridge sends nothing until a state
arrives, and the states of a refused peer are not taken); later it latches the e-stop.
:attr:`BridgeLoop.refused` holds the :class:`~robostar_sim.dds.PeerTypeMismatchError`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from robostar_sim.bridge import G1Bridge, HandSink
from robostar_sim.dds import (
    TOPIC_ARM_SDK,
    TOPIC_LOWCMD,
    TOPIC_LOWSTATE,
    DdsParticipant,
    PeerTypeGuard,
    PeerTypeMismatchError,
)
from robostar_sim.realtime import RateLoop
from robostar_sim.unitree_hg import LowCmd_, LowState_

__all__ = ["BridgeLoop"]


class BridgeLoop:
    """Connects a bridge to DDS.

    Args:
        bridge: The bridge (its config decides mode and arming).
        participant: DDS participant on the robot's domain / interface.
        hand_sink: Where armed hand commands go (e.g. the ROS node's publishers).
        clock: Time source [s] of the reference stamps and state arrival times (default: the
            monotonic clock; the ROS node passes ROS time). The loop's pacing always uses the
            monotonic clock.
        check_peer_types: Refuse peers whose type information differs (module docstring).
        type_check_every: Ticks between discovery checks once running.
    """

    def __init__(
        self,
        bridge: G1Bridge,
        participant: DdsParticipant,
        *,
        hand_sink: HandSink | None = None,
        clock: Callable[[], float] = time.monotonic,
        check_peer_types: bool = True,
        type_check_every: int = 50,
    ) -> None:
        self.bridge = bridge
        self.clock = clock
        self.participant = participant  # keeps the DDS entities alive
        self._state_reader = participant.reader(TOPIC_LOWSTATE, LowState_)
        self._guard = (
            PeerTypeGuard(
                participant,
                {TOPIC_LOWSTATE: LowState_, TOPIC_LOWCMD: LowCmd_, TOPIC_ARM_SDK: LowCmd_},
            )
            if check_peer_types
            else None
        )
        self._type_check_every = max(1, int(type_check_every))
        self._ticks = 0
        self.refused: PeerTypeMismatchError | None = None
        writer = None
        if bridge.config.armed:
            topic = TOPIC_ARM_SDK if bridge.config.mode == "arm_sdk" else TOPIC_LOWCMD
            writer = participant.writer(topic, LowCmd_)
        bridge.set_outputs(
            write_lowcmd=writer.write if writer is not None else None,
            hand_sink=hand_sink if bridge.config.armed else None,
        )
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: Exception | None = None  # first exception raised inside the loop
        self.loop: RateLoop | None = None

    @property
    def type_guard(self) -> PeerTypeGuard | None:
        """The discovery check of the robot topics' type information (None when disabled)."""
        return self._guard

    def tick(self, now: float) -> None:
        """One control step at `now` [s] (monotonic clock)."""
        self._ticks += 1
        due = not self.bridge.has_state or self._ticks % self._type_check_every == 0
        if self._guard is not None and due and self._guard.poll():
            self.refused = PeerTypeMismatchError(self._guard.mismatches)
            if self.bridge.has_state:
                self.bridge.estop(str(self.refused))
        if self.refused is not None and not self.bridge.has_state:
            self._state_reader.take_latest()  # a refused peer's states are never taken
            return
        state = self._state_reader.take_latest()
        if state is not None:
            self.bridge.on_lowstate(state, now)
        self.bridge.step(now)

    def run(self, duration_s: float | None = None) -> None:
        """Run in this thread for `duration_s` [s] (None: until :meth:`stop`)."""
        self.loop = RateLoop(
            self.bridge.config.control_rate_hz, duration_s=duration_s, stop=self._stop
        )
        for _ in self.loop:
            try:
                self.tick(self.clock())
            except Exception as e:  # never let the 500 Hz loop die silently: e-stop, go on
                if self.error is None:
                    self.error = e
                self.bridge.estop(f"exception in the control loop: {e!r}")

    def start(self) -> None:
        """Run in a background thread."""
        self._thread = threading.Thread(target=self.run, name="g1-bridge", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the loop and join the thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
