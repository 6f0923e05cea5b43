"""Readiness read from the ROS graph (state), not from log wording.

Each node creates its input endpoint only after its model has loaded (the generator its
``/robostar/text`` subscription, the retargeter its ``/robostar/sign_tokens`` subscription,
the ASR its ``/robostar/text`` publisher), so that endpoint in the graph means the node is
ready; a respawned node shows up as an endpoint with a new GID.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

from robostar_core import topics as T

READY: dict[str, tuple[str, str, str]] = {
    # launcher name: (topic, ROS node name, endpoint kind) created once the model is loaded
    "generator": (T.TEXT, "robostar_generator", "subscription"),
    "retarget": (T.SIGN_TOKENS, "robostar_retarget", "subscription"),
    "asr": (T.TEXT, "robostar_asr", "publisher"),
}


class GraphProbe:
    """A node of its own rclpy context in the test process that only reads the graph (it must
    run in the tested graph's ROS_DOMAIN_ID: take the ``ros_env`` fixture first)."""

    def __init__(self) -> None:
        import rclpy

        self._rclpy = rclpy
        self._ctx = rclpy.Context()
        rclpy.init(context=self._ctx)
        self.node = rclpy.create_node("test_graph_probe", context=self._ctx)

    def endpoints(self, name: str) -> set[bytes]:
        """GIDs of the endpoints that mark launcher node ``name`` as ready."""
        topic, node_name, kind = READY[name]
        infos = (
            self.node.get_subscriptions_info_by_topic(topic)
            if kind == "subscription"
            else self.node.get_publishers_info_by_topic(topic)
        )
        return {bytes(i.endpoint_gid) for i in infos if i.node_name == node_name}

    def wait_ready(
        self,
        name: str,
        *,
        other_than: Iterable[bytes] = (),
        timeout: float = 120.0,
        check: Callable[[], None] = lambda: None,
        log: Callable[[], str] = lambda: "",
    ) -> set[bytes]:
        """Wait until node ``name`` has a ready endpoint not in ``other_than`` (a respawned
        node's); returns the new GIDs. ``check`` runs on every poll (e.g. the launcher is
        alive) and ``log`` gives context for a timeout."""
        old = set(other_than)
        t_end = time.monotonic() + timeout
        while not (new := self.endpoints(name) - old):
            assert time.monotonic() < t_end, f"{name} not ready in {timeout} s:\n{log()[-4000:]}"
            check()
            time.sleep(0.1)
        return new

    def close(self) -> None:
        self.node.destroy_node()
        self._rclpy.shutdown(context=self._ctx)

    def __enter__(self) -> GraphProbe:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
