"""frame_prefix: robots in several namespaces keep their frames apart on one /tf.

Two sim_nodes under /robot1 and /robot2 (as `namespace:=robotN` launches them) both
published odom -> base_link, so a TF listener saw one robot jump between two poses.  With
``frame_prefix`` every frame id a sim_node publishes but the shared ``map`` carries it.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import pytest
from support.tf_capture import capture_tf

from conftest import ProcessLauncher, RosHarness, exe
from fuzzy_avoid.core.interfaces import SONAR_FRAMES, SONAR_TOPICS
from fuzzy_avoid.errors import ParameterError
from fuzzy_avoid.ros.params import coerce
from fuzzy_avoid.ros.specs import SIM_NODE
from sim_node.frames import odom_transform, static_transforms


def test_the_transforms_carry_the_prefix_but_map_does_not() -> None:
    first, *sonars = static_transforms(prefix="robot1/")
    assert (first.parent, first.child) == ("map", "robot1/odom")
    assert {t.parent for t in sonars} == {"robot1/base_link"}
    assert [t.child for t in sonars] == [f"robot1/{f}" for f in SONAR_FRAMES]
    # the numbers do not change with the names
    plain = static_transforms()
    assert [t[2:] for t in [first, *sonars]] == [t[2:] for t in plain]
    t = odom_transform((1.0, 2.0, 0.5), prefix="robot2/")
    assert (t.parent, t.child) == ("robot2/odom", "robot2/base_link")
    assert t[2:] == odom_transform((1.0, 2.0, 0.5))[2:]


def test_a_prefix_with_a_leading_slash_is_refused() -> None:
    param = next(p for p in SIM_NODE.params if p.name == "frame_prefix")
    assert param.default == ""
    assert coerce(param, "robot1/") == "robot1/"
    with pytest.raises(ParameterError, match="leading slash"):
        coerce(param, "/robot1/")
    with pytest.raises(ParameterError, match="white space"):
        coerce(param, "robot 1/")


@pytest.mark.ros
def test_every_published_frame_id_carries_the_prefix(ros: RosHarness) -> None:
    """In-process: the sonars, odom, bumper, scan and the odom -> base_link transform."""
    from sim_node.ros.node import SimNode

    node = SimNode(ros.context, overrides={"world": "lab_l4", "lockstep": True, "scan": True,
                                           "frame_prefix": "robot1/"})
    ros.add(node.node)
    assert [m.header.frame_id for m in node._ranges] == [f"robot1/{f}" for f in SONAR_FRAMES]
    assert (node._odom.header.frame_id, node._odom.child_frame_id) == ("robot1/odom",
                                                                       "robot1/base_link")
    assert node._bumper.header.frame_id == "robot1/base_link"
    assert node._scan is not None and node._scan.header.frame_id == "robot1/base_link"

    # TF: tf2_msgs is not importable here, so the publishers are captured
    _static, dynamic = capture_tf(node)
    node._step(0.3, 0.1)
    (odom,) = dynamic[-1].transforms
    assert (odom.header.frame_id, odom.child_frame_id) == ("robot1/odom", "robot1/base_link")


def _sim(procs: ProcessLauncher, ns: str) -> None:
    procs.start([*exe("sim_node"), "--ros-args", "-r", f"__ns:=/{ns}", "-p", "world:=lab_l4",
                 "-p", "lockstep:=true", "-p", "markers:=false", "-p",
                 f"frame_prefix:={ns}/"], name=f"sim_node-{ns}")


@pytest.mark.ros
def test_two_robots_in_two_namespaces_keep_apart(ros: RosHarness,
                                                 procs: ProcessLauncher) -> None:
    """Over DDS: each robot's odometry and sonars name its own frames; where tf2_msgs is
    installed, /tf carries one odom -> base_link per robot and neither robot jumps."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Range

    from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS

    for ns in ("robot1", "robot2"):
        _sim(procs, ns)
    probe = ros.node("frames_probe")
    odom: dict[str, list[Any]] = {"robot1": [], "robot2": []}
    sonar: dict[str, list[str]] = {"robot1": [], "robot2": []}
    for ns in odom:
        probe.create_subscription(Odometry, f"/{ns}/odom", odom[ns].append, SENSOR_SUB_QOS)
        probe.create_subscription(Range, f"/{ns}/{SONAR_TOPICS[4]}",
                                  lambda m, ns=ns: sonar[ns].append(m.header.frame_id),
                                  SENSOR_SUB_QOS)
    tf: list[Any] = []
    try:
        from tf2_msgs.msg import TFMessage

        probe.create_subscription(TFMessage, "/tf", tf.append, 100)
    except ImportError:
        TFMessage = None  # noqa: N806 -- the PyPI wheels have no tf2_msgs
    ros.spin_until(lambda: all(odom.values()) and all(sonar.values()),
                   what="odom and a sonar of both robots")
    for ns in odom:
        assert {(m.header.frame_id, m.child_frame_id) for m in odom[ns]} == {
            (f"{ns}/odom", f"{ns}/base_link")}
        assert set(sonar[ns]) == {f"{ns}/{SONAR_FRAMES[4]}"}
    if TFMessage is None:
        return
    # drive both (lockstep: every command is a step), robot2 turning: different poses
    from geometry_msgs.msg import Twist, Vector3  # pragma: no cover - a ROS install

    pubs = {ns: probe.create_publisher(Twist, f"/{ns}/cmd_vel", 10) for ns in odom}
    for k in range(20):
        for ns, pub in pubs.items():
            turn = 0.5 if ns == "robot2" else 0.0
            pub.publish(Twist(linear=Vector3(x=0.2), angular=Vector3(z=turn)))
        ros.spin_until(lambda k=k: all(len(o) > k + 1 for o in odom.values()),
                       what=f"step {k + 1} of both robots")
    ros.spin_until(lambda: len(tf) >= 30, what="transforms on /tf")
    by_child: dict[str, list[tuple[float, float]]] = {}
    for msg in tf:
        for t in msg.transforms:
            by_child.setdefault(t.child_frame_id, []).append(
                (t.transform.translation.x, t.transform.translation.y))
            assert t.header.frame_id.removesuffix("odom") + "base_link" == t.child_frame_id
    assert {"robot1/base_link", "robot2/base_link"} <= set(by_child)
    assert "base_link" not in by_child
    for child, xy in by_child.items():  # one robot's poses follow each other (< 0.5 m)
        jumps = [math.dist(a, b) for a, b in itertools.pairwise(xy)]
        assert max(jumps, default=0.0) < 0.5, (child, max(jumps))
