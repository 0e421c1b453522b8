"""Where a node's 24 sonar readings come from: 24 ``sensor_msgs/Range`` topics, or one
``sensor_msgs/LaserScan`` binned into the 24 sonar cones.

``input:=sonar`` (the default) listens on ``PREFIX/s01`` .. ``PREFIX/s24``; ``input:=scan``
listens on ``scan`` (remap it to the robot's lidar) and turns every scan into the 24
readings by :func:`fuzzy_avoid.core.laserscan.scan_to_sonar` -- the same ring geometry the
rule base was learned on, so a lidar robot drops in.  Either way the node gets
``deliver(index, value, stamp)`` per reading -- with ``sequence=True``, ``deliver(index,
value, stamp, sequence)``, the middleware's publication sequence number of the message
(None where the middleware gives none): the count each publisher keeps, so two publishers
on one topic show as a count that does not rise.  A scan delivers all 24 with its own
stamp, so one scan is one complete sonar scan.  A malformed message is dropped with a throttled
warning: it counts as no reading, and the node's staleness rules then stop the robot.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import LaserScan, Range

from fuzzy_avoid.core.interfaces import BASE_FRAME, SCAN, SONAR_FRAMES, sonar_topics
from fuzzy_avoid.core.laserscan import scan_to_sonar
from fuzzy_avoid.ros.convert import stamp_to_seconds
from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS

#: Seconds between two repeats of the same warning about input messages.
_WARN_PERIOD = 5.0

Deliver = Callable[..., None]


class ReadingInput:
    """Subscribes the node's reading topics; ``deliver(index 0..23, value m, stamp s)``
    (and the sequence number, with ``sequence``)."""

    def __init__(self, node: Node, deliver: Deliver, *, kind: str = "sonar",
                 sonar_prefix: str = "sonar",
                 scan_origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 sequence: bool = False) -> None:
        if kind not in ("sonar", "scan"):
            raise ValueError(f"input must be 'sonar' or 'scan', got {kind!r}")
        self.node = node
        self.kind = kind
        self.deliver = deliver
        self.sequence = sequence
        x, y, yaw = scan_origin
        self.origin = (float(x), float(y), float(yaw))
        self.log = node.get_logger()
        self._warned_frames: set[int] = set()
        self._warned_scan_frame = False
        self.subscriptions: list[Any] = []
        self.topics: tuple[str, ...] = ()
        if kind == "sonar":
            self.subscriptions = [
                node.create_subscription(Range, topic, partial(self._on_range, k),
                                         SENSOR_SUB_QOS)
                for k, topic in enumerate(sonar_topics(sonar_prefix))]
        else:
            self.topics = (SCAN,)
            # (rclpy's type says one argument; it hands a second, the message info, to a
            # callback that takes two)
            on_scan: Any = self._on_scan
            self.subscriptions = [node.create_subscription(LaserScan, SCAN, on_scan,
                                                           SENSOR_SUB_QOS)]
        #: The topics read, resolved (namespace and remapping applied): what the log names.
        self.topics = tuple(str(sub.topic_name) for sub in self.subscriptions)

    def describe(self) -> str:
        """One phrase for the start-up log line."""
        if self.kind == "sonar":
            return f"sonars on {self.topics[0]} .. {self.topics[-1]}"
        where = ("at the robot centre" if not any(self.origin) else
                 f"at ({self.origin[0]:g}, {self.origin[1]:g}) m, yaw {self.origin[2]:g} rad")
        return f"LaserScan on {self.topics[0]} ({where}) binned into the 24 sonar cones"

    def _on_range(self, index: int, msg: Any, info: Any) -> None:
        try:
            value = float(msg.range)
            stamp = stamp_to_seconds(msg.header.stamp)
        except Exception as exc:  # noqa: BLE001 -- a bad message is no reading
            self.log.warning(f"{self.topics[index]}: ignored a reading: {exc}",
                             throttle_duration_sec=_WARN_PERIOD)
            return
        # (a frame_prefix such as 'robot1/' before the frame is a namespaced robot's)
        if msg.header.frame_id.rsplit("/", 1)[-1] != SONAR_FRAMES[index] and \
                index not in self._warned_frames:
            self._warned_frames.add(index)
            self.log.warning(f"{self.topics[index]}: frame_id '{msg.header.frame_id}' "
                             f"(expected '{SONAR_FRAMES[index]}'); using the reading by its "
                             f"topic")
        if self.sequence:
            self.deliver(index, value, stamp, _sequence(info))
        else:
            self.deliver(index, value, stamp)

    def _on_scan(self, msg: Any, info: Any) -> None:
        try:
            readings = scan_to_sonar(np.asarray(msg.ranges, dtype=np.float64),
                                     msg.angle_min, msg.angle_increment, msg.range_min,
                                     msg.range_max, origin=self.origin)
            stamp = stamp_to_seconds(msg.header.stamp)
        except Exception as exc:  # noqa: BLE001 -- InputError or a broken message
            self.log.warning(f"{self.topics[0]}: ignored a scan: {exc}",
                             throttle_duration_sec=_WARN_PERIOD)
            return
        frame = msg.header.frame_id
        if frame.rsplit("/", 1)[-1] not in ("", BASE_FRAME) and not any(self.origin) and \
                not self._warned_scan_frame:
            self._warned_scan_frame = True
            self.log.warning(f"{self.topics[0]}: frame_id '{frame}' is read as if the lidar "
                             f"sat at the centre of {BASE_FRAME}; give its pose with scan_x, "
                             f"scan_y, scan_yaw")
        seq = _sequence(info)
        for k, value in enumerate(readings.tolist()):
            if self.sequence:
                self.deliver(k, value, stamp, seq)
            else:
                self.deliver(k, value, stamp)


def _sequence(info: Any) -> int | None:
    """The publication sequence number of a message's info (rclpy's dict), if any."""
    try:
        seq = info.get("publication_sequence_number") if info is not None else None
    except AttributeError:
        return None
    return int(seq) if isinstance(seq, int) and seq > 0 else None


__all__ = ["ReadingInput"]
