"""Message fields to plain numbers and back: stamps, orientations, message types.

The only place that knows how a ``builtin_interfaces/Time`` or a ``geometry_msgs``
orientation becomes numbers, so every node reads them the same way.
"""

from __future__ import annotations

import importlib
from typing import Any

from fuzzy_avoid.core.angles import yaw_of_quaternion


def stamp_to_seconds(stamp: Any) -> float:
    """builtin_interfaces/Time -> float seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def yaw_of(orientation: Any) -> float:
    """The yaw (rad) of a geometry_msgs/Quaternion."""
    return yaw_of_quaternion(float(orientation.x), float(orientation.y), float(orientation.z),
                             float(orientation.w))


def message_class(msgtype: str) -> Any:
    """'pkg/msg/Name' -> the Python message class (ImportError/AttributeError if unknown)."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


__all__ = ["message_class", "stamp_to_seconds", "yaw_of"]
