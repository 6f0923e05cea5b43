"""The node entry-point idiom of ROS 2 Jazzy, written once for every RoBoSTAR node.

``rclpy.init``; build the node; spin until Ctrl-C, SIGTERM (the launcher sends SIGINT, then
SIGTERM) or an external shutdown; always destroy the node (its ``destroy_node`` stops worker
threads) and ``rclpy.try_shutdown``. (``with rclpy.init():`` exists only from Rolling on.)
SIGINT and SIGTERM only set a flag (:func:`stop_on_signals`) that the spin loop checks between
callbacks: rclpy's own handler raises ``KeyboardInterrupt`` wherever the main thread happens to
be, which may be half-way through a callback (a bag file being rotated, a command being built).

``log_event`` logs a pipeline event at the severity its state calls for (one call site per
severity, as rclpy requires). ``subscribe_any_publisher`` makes a user-facing input hear every
ordinary publisher, whatever its reliability and durability, each sample once.
``wait_for_subscriber`` is the other idiom the tools share: before publishing on a VOLATILE
topic (``/robostar/audio``), a message sent before the publisher has *matched* the intended
subscriber is simply lost, and a matched count > 0 may only mean that a recorder matched.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

__all__ = [
    "DedupedInput",
    "log_event",
    "quiet_third_party_progress",
    "run_node",
    "stop_on_signals",
    "subscribe_any_publisher",
    "wait_for_subscriber",
]


MAX_LOG_CHARS = 400


def log_event(logger: Any, message: str, *, problem: bool) -> None:
    """Log ``message`` at WARN when ``problem`` else at INFO (cut to ``MAX_LOG_CHARS``).

    rclpy remembers the severity of every logging call site and raises ``ValueError: Logger
    severity cannot be changed between calls`` when one line logs at two severities, so the
    two severities are two call sites here (never ``(warn if bad else info)(message)``).
    """
    if len(message) > MAX_LOG_CHARS:  # ids and texts come from publishers: bound the line
        message = message[:MAX_LOG_CHARS] + f"... [{len(message)} characters]"
    if problem:
        logger.warning(message)
    else:
        logger.info(message)


def stop_on_signals(signals: tuple[int, ...] | None = None) -> threading.Event:
    """Make ``signals`` (default SIGINT and SIGTERM) set the returned event, nothing else.

    For a process that ran ``rclpy.init(signal_handler_options=SignalHandlerOptions.NO)``
    and spins while the event is clear. Call from the main thread (Python runs signal handlers
    there, between two bytecodes of whatever it is doing: here that only sets the flag).
    """
    import signal

    stop = threading.Event()
    for sig in signals or (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    return stop


def quiet_third_party_progress() -> None:
    """No progress bars of Hugging Face libraries in node output (transformers draws one per
    model load, "Loading weights: 0%|...", into every node log that loads a backbone)."""
    import os
    import sys

    os.environ.setdefault("HF_HUB_DISABLE_PROGRESS_BARS", "1")  # read when they are imported
    if "transformers" in sys.modules:
        from transformers.utils import logging as hf_logging

        hf_logging.disable_progress_bar()
    if "huggingface_hub" in sys.modules:
        from huggingface_hub.utils import disable_progress_bars

        disable_progress_bars()


def run_node(make_node: Callable[[], Any], args: list[str] | None = None) -> None:
    """Run ``make_node()`` until a signal or shutdown; see the module docstring."""
    quiet_third_party_progress()
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    try:
        node = make_node()  # Ctrl-C while loading still interrupts (KeyboardInterrupt)
        stop = stop_on_signals()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def _spin_until(node: Any, ready: Any, timeout: float) -> bool:
    """Spin ``node`` until ``ready()``; False after ``timeout`` seconds [s], never longer."""
    import time

    import rclpy

    t_end = time.monotonic() + timeout
    while not ready():
        if time.monotonic() >= t_end:
            return False
        rclpy.spin_once(node, timeout_sec=0.05)
    return True


def wait_for_subscriber(
    node: Any, publisher: Any, topic: str, *, node_name: str | None, timeout: float
) -> bool:
    """Spin ``node`` until ``publisher`` has matched every subscriber of ``topic`` that the
    graph shows, one of them belonging to the node ``node_name`` (any node if ``None``).

    Returns False after ``timeout`` seconds [s] without that; never blocks longer.
    """

    def ready() -> bool:
        subs = node.get_subscriptions_info_by_topic(topic)
        wanted = any(node_name is None or s.node_name == node_name for s in subs)
        return wanted and publisher.get_subscription_count() >= len(subs)

    return _spin_until(node, ready, timeout)


def wait_for_publisher(
    node: Any, subscription: Any, topic: str, *, node_name: str, timeout: float
) -> bool:
    """Spin ``node`` until ``subscription`` has matched every publisher of ``topic`` that the
    graph shows, one of them belonging to the node ``node_name``.

    For a VOLATILE topic whose first sample must not be missed (a process that has just
    started, or a peer that has just been respawned, can take seconds to discover). Returns
    False after ``timeout`` seconds [s] without that; never blocks longer.
    """

    def ready() -> bool:
        pubs = node.get_publishers_info_by_topic(topic)
        wanted = any(p.node_name == node_name for p in pubs)
        return wanted and subscription.get_publisher_count() >= len(pubs)

    return _spin_until(node, ready, timeout)


class DedupedInput:
    """Pass each sample to ``callback`` once, however many subscriptions received it.

    The key of a sample is (source timestamp, publication sequence number) from rclpy's
    ``MessageInfo``: the same sample delivered by two subscriptions carries the same pair.
    The last ``remember`` keys are kept (a bounded LRU).
    """

    def __init__(self, callback: Callable[[Any], None], *, remember: int = 512) -> None:
        self.callback = callback
        self.remember = int(remember)
        self._seen: OrderedDict[tuple[Any, Any], None] = OrderedDict()
        self.duplicates = 0

    def __call__(self, msg: Any, info: Any) -> None:
        key = (info.get("source_timestamp"), info.get("publication_sequence_number"))
        if key[0] is not None and key in self._seen:
            self.duplicates += 1
            return
        self._seen[key] = None
        while len(self._seen) > self.remember:
            self._seen.popitem(last=False)
        self.callback(msg)


def subscribe_any_publisher(
    node: Any,
    msg_type: Any,
    topic: str,
    callback: Callable[[Any], None],
    *,
    on_matched: Callable[[int], None] | None = None,
    follow_publishers: bool = False,
    discovery_period_s: float = 0.25,
) -> list[Any]:
    """Subscribe a user-facing input so that every ordinary publisher is heard, once.

    DDS matches a subscription only with publishers whose QoS it is compatible with: a
    TRANSIENT_LOCAL reader never matches a VOLATILE writer (``ros2 topic pub``, a plain
    ``create_publisher(T, topic, 10)``), and a RELIABLE reader never matches a BEST_EFFORT
    writer. So up to three subscriptions are made and their deliveries de-duplicated
    (:class:`DedupedInput`):

    * the topic's own profile (``topics.qos_profile``: RELIABLE, TRANSIENT_LOCAL, lifespan)
      hears late-joining short-lived publishers such as ``say.py``, and the lifespan bounds
      replay, so no stale sentence is performed;
    * RELIABLE + VOLATILE hears ordinary reliable publishers of either durability;
    * BEST_EFFORT + VOLATILE hears sensor-style publishers.

    A VOLATILE reader never receives retained history, so only the first subscription can
    replay, and only within the lifespan.

    ``follow_publishers``: make the reliable volatile subscription at once, and each of the
    other two only when discovery shows a publisher that needs it (transient-local,
    best-effort; polled every ``discovery_period_s``), as rosbag2's recorder adapts. A
    transient-local publisher's retained samples then arrive once that subscription matches. A
    subscription a publisher is incompatible with makes that publisher log "incompatible QoS":
    with this, a default publisher alone never sees one (only beside a transient-local or
    best-effort publisher of the same topic, whose subscriptions it cannot match).

    ``on_matched(n)`` is called when the topic's own-profile subscription has matched one more
    publisher, with the number matched now (DDS discovery is done for it).
    """
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from robostar_core import topics as T

    own = T.qos_profile(topic)
    depth = T.TOPICS[topic].depth
    volatile_reliable = QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
    volatile_best_effort = QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )

    events = None  # no event handler (an executor waitable) unless someone listens
    if on_matched is not None:

        def matched(info: Any) -> None:
            if info.current_count_change > 0:
                on_matched(int(info.current_count))

        events = SubscriptionEventCallbacks(matched=matched)
    deduped = DedupedInput(callback)

    def make(kind: str) -> Any:
        if kind == "own":
            return node.create_subscription(msg_type, topic, deduped, own, event_callbacks=events)
        qos = volatile_reliable if kind == "reliable" else volatile_best_effort
        return node.create_subscription(msg_type, topic, deduped, qos)

    if not follow_publishers:
        return [make("own"), make("reliable"), make("best_effort")]

    subs = {"reliable": make("reliable")}
    out = [subs["reliable"]]

    def discover() -> None:
        for info in node.get_publishers_info_by_topic(topic):
            q = info.qos_profile
            if q.reliability == ReliabilityPolicy.BEST_EFFORT and "best_effort" not in subs:
                subs["best_effort"] = make("best_effort")
                out.append(subs["best_effort"])
            if q.durability == DurabilityPolicy.TRANSIENT_LOCAL and "own" not in subs:
                subs["own"] = make("own")
                out.append(subs["own"])

    discover()
    node.create_timer(discovery_period_s, discover)
    return out
