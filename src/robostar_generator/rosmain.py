"""The node entry-point idiom of ROS 2 Jazzy, written once for every RoBoSTAR node.

``rclpy.init``; build the node; spin until Ctrl-C or an external shutdown (the launcher's
SIGINT/SIGTERM); always destroy the node (its ``destroy_node`` stops worker threads) and
``rclpy.try_shutdown``. (``with rclpy.init():`` exists only from Rolling on.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["run_node"]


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
