"""Helpers that write REAL demonstration bags for the tests (no test functions here).

Bags are written with rosbags' ``Writer`` (MCAP and sqlite3 storage) or with the ``mcap``
package's ``Writer``, with messages serialised by rosbags' Jazzy typestore, exactly like
a recording of the simulator: per step one scan (24 ``sensor_msgs/msg/Range``) followed
10 ms later by one ``geometry_msgs/msg/Twist`` on ``cmd_vel``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.constants import L_MAX, L_MIN, SONAR_COUNT, TIME_STEP, Y2_MAX, Y2_MIN
from fuzzy_avoid.core.sensing import group_distances

RANGE = "sensor_msgs/msg/Range"
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
T0 = 1_700_000_000 * 10**9
STEP_NS = int(TIME_STEP * 1e9)
CMD_DELAY_NS = 10_000_000

_TS: Any = None


def typestore() -> Any:
    global _TS
    if _TS is None:
        from rosbags.typesys import Stores, get_typestore

        _TS = get_typestore(Stores.ROS2_JAZZY)
    return _TS


def range_cdr(value: float, k: int, stamp_ns: int) -> bytes:
    ts = typestore()
    t = ts.types
    msg = t[RANGE](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](
                sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9
            ),
            frame_id=f"sonar_{k:02d}",
        ),
        radiation_type=0, field_of_view=math.radians(15.0), min_range=L_MIN,
        max_range=L_MAX, range=float(value), variance=0.0,
    )
    return bytes(ts.serialize_cdr(msg, RANGE))


def twist_cdr(angular_z: float, linear_x: float = 0.15) -> bytes:
    ts = typestore()
    v3 = ts.types["geometry_msgs/msg/Vector3"]
    msg = ts.types[TWIST](
        linear=v3(x=linear_x, y=0.0, z=0.0), angular=v3(x=0.0, y=0.0, z=angular_z)
    )
    return bytes(ts.serialize_cdr(msg, TWIST))


def twist_stamped_cdr(angular_z: float, linear_x: float = 0.15, stamp_ns: int = 0,
                      frame_id: str = "base_link") -> bytes:
    """A geometry_msgs/msg/TwistStamped, as a node with ``stamped:=true`` publishes it."""
    ts = typestore()
    t = ts.types
    v3 = t["geometry_msgs/msg/Vector3"]
    msg = t[TWIST_STAMPED](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](
                sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9
            ),
            frame_id=frame_id,
        ),
        twist=t[TWIST](linear=v3(x=linear_x, y=0.0, z=0.0),
                       angular=v3(x=0.0, y=0.0, z=angular_z)),
    )
    return bytes(ts.serialize_cdr(msg, TWIST_STAMPED))


def steering_law(d: np.ndarray) -> np.ndarray:
    """A simple demonstrator: turn away from the nearer side, harder when the front is near.

    Groups 1-2 are on the left, 4-5 on the right (docs/design.md); y2 > 0 turns left.
    """
    d = np.atleast_2d(d)
    left = np.minimum(d[:, 0], d[:, 1])
    right = np.minimum(d[:, 3], d[:, 4])
    urgency = 1.0 + 1.5 * np.clip((1.2 - d[:, 2]) / 0.9, 0.0, 1.0)
    return np.clip(0.25 * urgency * np.tanh(2.0 * (left - right)), Y2_MIN, Y2_MAX)


def random_scans(n: int, rng: np.random.Generator, *, specials: bool = True) -> np.ndarray:
    """(n, 24) sonar readings; some +inf (no echo) and -inf (too close) when ``specials``."""
    r = rng.uniform(0.12, 2.05, size=(n, SONAR_COUNT))
    if specials:
        r[rng.random((n, SONAR_COUNT)) < 0.08] = np.inf
        r[rng.random((n, SONAR_COUNT)) < 0.02] = -np.inf
    return r


@dataclass
class Recording:
    """What a synthetic bag holds and what read_pairs must find in it."""

    ranges: np.ndarray  # (n, 24) as published (float64 values before float32 storage)
    angular_z: np.ndarray  # (n,)
    expected_d: np.ndarray  # (n, 5) from the float32-rounded readings
    expected_y2d: np.ndarray  # (n,)


def recording(
    n: int, seed: int = 0, law: Callable[[np.ndarray], np.ndarray] = steering_law,
    specials: bool = True,
) -> Recording:
    rng = np.random.default_rng(seed)
    return recording_of(random_scans(n, rng, specials=specials), law)


def recording_of(
    ranges: np.ndarray, law: Callable[[np.ndarray], np.ndarray] = steering_law
) -> Recording:
    """A recording of given readings (n, 24), the commands from ``law``."""
    stored = ranges.astype(np.float32).astype(np.float64)
    d, _ = group_distances(stored, unusable="nan")
    y2d = law(d)
    return Recording(ranges, y2d / TIME_STEP, d, y2d)


def messages_of(
    rec: Recording, *, namespace: str = "/", skip_sonar: Sequence[tuple[int, int]] = (),
    stamped: bool = False,
) -> list[tuple[str, str, int, bytes]]:
    """(topic, type, log time ns, cdr) for a recording; ``skip_sonar`` = (step, k) to drop;
    ``stamped``: commands as TwistStamped (header stamp = the scan's)."""
    skip = set(skip_sonar)
    out = []
    for step in range(len(rec.angular_z)):
        t = T0 + step * STEP_NS
        for k in range(1, SONAR_COUNT + 1):
            if (step, k) in skip:
                continue
            data = range_cdr(rec.ranges[step, k - 1], k, t)
            out.append((f"{namespace}sonar/s{k:02d}", RANGE, t, data))
        if stamped:
            out.append((f"{namespace}cmd_vel", TWIST_STAMPED, t + CMD_DELAY_NS,
                        twist_stamped_cdr(rec.angular_z[step], stamp_ns=t)))
        else:
            out.append((f"{namespace}cmd_vel", TWIST, t + CMD_DELAY_NS,
                        twist_cdr(rec.angular_z[step])))
    return out


def write_rosbag(
    path: Path, messages: Sequence[tuple[str, str, int, bytes]], *, storage: str = "mcap",
    extra_topics: Sequence[tuple[str, str]] = (),
) -> Path:
    """A rosbag2 directory (metadata.yaml v9) written by rosbags' Writer."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    conns: dict[str, Any] = {}
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        for topic, msgtype in extra_topics:
            conns[topic] = writer.add_connection(topic, msgtype, typestore=typestore())
        for topic, msgtype, stamp, data in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=typestore())
            writer.write(conns[topic], stamp, data)
    return path


def write_mcap_unfinished(
    path: Path, messages: Sequence[tuple[str, str, int, bytes]], *, chunk_size: int = 4096,
    finish: bool = False, compression: str = "lz4",
) -> Path:
    """An MCAP file written with the ``mcap`` Writer, ros2 profile; never finished unless asked."""
    from mcap.writer import CompressionType, Writer

    ts = typestore()
    fh = path.open("wb")
    kind = {"lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD,
            "none": CompressionType.NONE}[compression]
    writer = Writer(fh, chunk_size=chunk_size, compression=kind)
    writer.start(profile="ros2", library="fuzzy_avoid tests")
    schemas: dict[str, int] = {}
    channels: dict[str, int] = {}
    for topic, msgtype, stamp, data in messages:
        if msgtype not in schemas:
            text, _ = ts.generate_msgdef(msgtype, ros_version=2)
            schemas[msgtype] = writer.register_schema(msgtype, "ros2msg", text.encode())
        if topic not in channels:
            channels[topic] = writer.register_channel(topic, "cdr", schemas[msgtype])
        writer.add_message(channels[topic], log_time=stamp, data=data, publish_time=stamp)
    if finish:
        writer.finish()
    fh.close()
    return path
