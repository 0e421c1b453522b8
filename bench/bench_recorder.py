"""Recorder throughput: fuzzy_avoid.bag.writer vs rosbags' own rosbag2 MCAP writer, same run.

Writes the same stream -- a demonstration of 3000 decision steps, each 24 sonar Range
messages, one Odometry and one Twist (78 000 messages, real CDR bytes) -- with

* ``BagRecorder`` (zstd chunks, the 0.5 s flush forced after every 0.3 s step of data as
  in real time, so this is its slowest setting), and
* ``rosbags.rosbag2.Writer`` (MCAP storage, no compression: its default; it has no flush),

and prints messages per second for both, the ratio, and the bytes per training pair.  The
recorder must keep up with far more than a real robot produces (87 messages/s); the ratio
says what the crash safety and the compression cost.  No ROS needed.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from fuzzy_avoid.bag.metadata import TopicSpec, qos_profile_dict
from fuzzy_avoid.bag.writer import BagRecorder

STEPS = 3000
SONARS = [f"/sonar/s{k:02d}" for k in range(1, 25)]


def _messages() -> list[tuple[str, str, bytes]]:
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    t = ts.types
    header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=1, nanosec=2),
                                      frame_id="sonar_01")
    rng = t["sensor_msgs/msg/Range"](header=header, radiation_type=0, field_of_view=0.2618,
                                     min_range=0.1, max_range=2.1, range=1.23, variance=0.0)
    vec = t["geometry_msgs/msg/Vector3"]
    twist = t["geometry_msgs/msg/Twist"](linear=vec(x=0.15, y=0.0, z=0.0),
                                         angular=vec(x=0.0, y=0.0, z=-0.3))
    odom = t["nav_msgs/msg/Odometry"](
        header=header, child_frame_id="base_link",
        pose=t["geometry_msgs/msg/PoseWithCovariance"](
            pose=t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=1.0, y=2.0, z=0.0),
                orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
            covariance=__import__("numpy").zeros(36)),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](
            twist=twist, covariance=__import__("numpy").zeros(36)))
    r = bytes(ts.serialize_cdr(rng, "sensor_msgs/msg/Range"))
    o = bytes(ts.serialize_cdr(odom, "nav_msgs/msg/Odometry"))
    w = bytes(ts.serialize_cdr(twist, "geometry_msgs/msg/Twist"))
    step = [(s, "sensor_msgs/msg/Range", r) for s in SONARS]
    step += [("/odom", "nav_msgs/msg/Odometry", o), ("/cmd_vel", "geometry_msgs/msg/Twist", w)]
    return step


def bench_recorder(path: Path, step: list[tuple[str, str, bytes]]) -> tuple[float, int]:
    clock = {"ns": 1_700_000_000_000_000_000, "mono": 0.0}
    rec = BagRecorder(path, clock_ns=lambda: clock["ns"], monotonic=lambda: clock["mono"])
    rec.open()
    for topic, msgtype, _ in step:
        rec.add_topic(TopicSpec(topic, msgtype, (qos_profile_dict(),)))
    start = time.perf_counter()
    for _ in range(STEPS):
        for topic, _, data in step:
            rec.write(topic, clock["ns"], data)
        clock["ns"] += 300_000_000
        clock["mono"] += 0.6  # every step past the flush period: a flush per step
        rec.tick()
    rec.close()
    return time.perf_counter() - start, (path / f"{path.name}_0.mcap").stat().st_size


def bench_rosbags(path: Path, step: list[tuple[str, str, bytes]]) -> tuple[float, int]:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {topic: writer.add_connection(topic, msgtype, typestore=ts)
             for topic, msgtype, _ in step}
    t = 1_700_000_000_000_000_000
    start = time.perf_counter()
    for _ in range(STEPS):
        for topic, _, data in step:
            writer.write(conns[topic], t, data)
        t += 300_000_000
    writer.close()
    size = sum(f.stat().st_size for f in path.glob("*.mcap"))
    return time.perf_counter() - start, size


def main() -> int:
    step = _messages()
    n = STEPS * len(step)
    with tempfile.TemporaryDirectory() as tmp:
        base, base_size = bench_rosbags(Path(tmp) / "rosbags", step)
        ours, our_size = bench_recorder(Path(tmp) / "ours", step)
    print(f"messages: {n} ({STEPS} steps of {len(step)})")
    print(f"teleop.recorder (zstd, flush every step): {n / ours:10.0f} msg/s, "
          f"{our_size / STEPS:7.1f} bytes/pair, {our_size / 1e6:.2f} MB")
    print(f"rosbags Writer  (mcap, no compression):   {n / base:10.0f} msg/s, "
          f"{base_size / STEPS:7.1f} bytes/pair, {base_size / 1e6:.2f} MB")
    print(f"ratio (recorder time / rosbags time): {ours / base:.2f}")
    print(f"real robot/simulator in real time: {len(step) / 0.3:.0f} msg/s "
          f"(recorder headroom {n / ours / (len(step) / 0.3):.0f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
