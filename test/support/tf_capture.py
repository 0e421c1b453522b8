"""sim_node's TF path without tf2_msgs (the PyPI wheels lack it): its two TF publishers
replaced by lists that keep what is published (no test functions here)."""

from __future__ import annotations

from typing import Any


class Capture(list):  # type: ignore[type-arg]
    """A publisher that keeps every message."""

    def publish(self, msg: Any) -> None:
        self.append(msg)


class FakeTFMessage:
    """tf2_msgs/TFMessage's one field."""

    def __init__(self) -> None:
        self.transforms: list[Any] = []


def capture_tf(node: Any) -> tuple[Capture, Capture]:
    """Make a SimNode publish TF into (static, dynamic) captures from its next step on."""
    node._tf_msg_class = FakeTFMessage
    node._tf_static_pub, node._tf_pub = Capture(), Capture()
    return node._tf_static_pub, node._tf_pub


__all__ = ["Capture", "FakeTFMessage", "capture_tf"]
