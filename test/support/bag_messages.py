"""Single messages as CDR bytes and a recorder on a hand-driven clock (no ROS needed)."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from fuzzy_avoid.bag.metadata import TopicSpec, qos_profile_dict
from fuzzy_avoid.bag.writer import BagRecorder

RANGE = "sensor_msgs/msg/Range"
TWIST = "geometry_msgs/msg/Twist"
T0 = 1_700_000_000_000_000_000


@functools.cache
def _store() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def range_cdr(value: float, sec: int = 0) -> bytes:
    ts = _store()
    header = ts.types["std_msgs/msg/Header"](
        stamp=ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=0), frame_id="sonar_01")
    msg = ts.types[RANGE](header=header, radiation_type=0, field_of_view=0.2618,
                          min_range=0.1, max_range=2.1, range=value, variance=0.0)
    return bytes(ts.serialize_cdr(msg, RANGE))


def twist_cdr(v: float, w: float) -> bytes:
    ts = _store()
    vec = ts.types["geometry_msgs/msg/Vector3"]
    msg = ts.types[TWIST](linear=vec(x=v, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=w))
    return bytes(ts.serialize_cdr(msg, TWIST))


class FakeClock:
    """Both clocks of the recorder, advanced by hand."""

    def __init__(self) -> None:
        self.ns = T0
        self.mono = 0.0

    def advance(self, seconds: float) -> None:
        self.ns += int(seconds * 1e9)
        self.mono += seconds


def make_recorder(path: Path, clock: FakeClock | None = None, **kw: Any) -> BagRecorder:
    clock = clock or FakeClock()
    rec = BagRecorder(path, clock_ns=lambda: clock.ns, monotonic=lambda: clock.mono, **kw)
    rec.open()
    offered = (qos_profile_dict(history="unknown", depth=0),)
    rec.add_topic(TopicSpec("/sonar/s01", RANGE, offered))
    rec.add_topic(TopicSpec("/cmd_vel", TWIST, offered))
    return rec
