"""The node entry-point idiom of ROS 2 Jazzy, written once for every RoBoSTAR node.

``rclpy.init``; build the node; spin until Ctrl-C or an external shutdown (the launcher's
SIGINT/SIGTERM); always destroy the node (its ``destroy_node`` stops worker threads) and
``rclpy.try_shutdown``. (``with rclpy.init():`` exists only from Rolling on.)

``wait_for_subscriber`` is the other idiom the tools share: before publishing on a VOLATILE
topic (``/robostar/audio``), a message sent before the publisher has *matched* the intended
subscriber is simply lost, and a matched count > 0 may only mean that a recorder matched.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["run_node", "wait_for_subscriber"]


def run_node(make_node: Callable[[], Any], args: list[str] | None = None) -> None:
    """Run ``make_node()`` until shutdown; see the module docstring."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def wait_for_subscriber(
    node: Any, publisher: Any, topic: str, *, node_name: str | None, timeout: float
) -> bool:
    """Spin ``node`` until ``publisher`` has matched every subscriber of ``topic`` that the
    graph shows, one of them belonging to the node ``node_name`` (any node if ``None``).

    Returns False after ``timeout`` seconds [s] without that; never blocks longer.
    """
    import time

    import rclpy

    def ready() -> bool:
        subs = node.get_subscriptions_info_by_topic(topic)
        wanted = any(node_name is None or s.node_name == node_name for s in subs)
        return wanted and publisher.get_subscription_count() >= len(subs)

    t_end = time.monotonic() + timeout
    while not ready():
        if time.monotonic() >= t_end:
            return False
        rclpy.spin_once(node, timeout_sec=0.05)
    return True
