"""Names and conventions shared by every node (ROS-free, so tests and bag code can use them).

Topics are relative names, so a namespace or a remap works (docs/design.md); ``/clock``
is absolute, as every node's time source reads it:

========================  ===================================  =============================
topic                     type                                 who
========================  ===================================  =============================
``sonar/s01`` .. ``s24``  ``sensor_msgs/msg/Range``            sim_node (or a real driver)
``cmd_vel``               ``geometry_msgs/msg/Twist`` (or      teleop, trainer, avoidance
                          ``TwistStamped``: ``stamped``)
``odom``                  ``nav_msgs/msg/Odometry``            sim_node
``bumper``                ``sensor_msgs/msg/Range``            sim_node, once per step
``/clock`` (absolute)     ``rosgraph_msgs/msg/Clock``          sim_node, on sim time
``scan``                  ``sensor_msgs/msg/LaserScan``        sim_node (``scan:=true``)
``goal_pose``             ``geometry_msgs/msg/PoseStamped``    RViz, tests, the demo
``goal_reached``          ``geometry_msgs/msg/PoseStamped``    avoidance, at arrival
``initialpose``           ``geometry_msgs/msg/PoseWithCovarianceStamped``  RViz
``world_markers``         ``visualization_msgs/msg/MarkerArray``  sim_node
========================  ===================================  =============================

Services (``std_srvs/srv/Trigger``), in the node's private namespace as ROS nodes keep
theirs, so two nodes never collide: ``~/reset`` of sim_node (``/sim_node/reset``),
``~/reload`` of avoidance (``/avoidance/reload``); a namespace or ``__node:=`` moves them
with the node.

Conventions:

* ``cmd_vel``: linear.x = v (m/s), angular.z = Δθ/ΔT (rad/s), so a controller's steering
  per step y2 is angular.z · ΔT.
* A *scan* is the 24 sonar readings of one decision step.  The simulator stamps all 24
  (and ``odom`` and ``bumper``) of a scan with the same time; real drivers may not.
* ``bumper`` is a contact sensor in REP 117 form (``min_range == max_range == 0``):
  ``-inf`` when the step that led to this scan ended in a collision (the scan then shows
  the pose *after* the collision policy acted, e.g. after backtracking), ``+inf`` otherwise.
  It carries the scan's stamp, which is how a learner ties the collision to the step.
* Lockstep (``sim_node`` parameter ``lockstep``): the simulator publishes a scan, waits for
  the next ``cmd_vel``, steps once by ΔT, publishes ``clock`` and the next scan.  While it
  waits it re-publishes the current scan (same stamp) now and then, so a controller that
  starts late still gets one; a controller answers each stamp at most once.
* Frames (REP 103/105): ``base_link`` for the robot, ``sonar_NN`` for sonar NN, ``odom``
  for odometry (its origin is the world origin in the simulator), ``map`` for the world
  and its markers.
"""

from __future__ import annotations

from fuzzy_avoid.core.constants import SONAR_COUNT

#: The default namespace of the sonar topics (a node's ``sonar_prefix`` parameter).
SONAR_PREFIX = "sonar"


def sonar_topics(prefix: str = SONAR_PREFIX) -> tuple[str, ...]:
    """``PREFIX/s01`` .. ``PREFIX/s24``."""
    return tuple(f"{prefix.rstrip('/')}/s{k:02d}" for k in range(1, SONAR_COUNT + 1))


SONAR_TOPICS: tuple[str, ...] = sonar_topics()
SONAR_FRAMES: tuple[str, ...] = tuple(f"sonar_{k:02d}" for k in range(1, SONAR_COUNT + 1))
CMD_VEL = "cmd_vel"
ODOM = "odom"
BUMPER = "bumper"
#: Absolute: a node on ``use_sim_time`` reads ``/clock`` whatever its namespace.
CLOCK = "/clock"
SCAN = "scan"
GOAL_POSE = "goal_pose"
#: Where the avoidance node reports arrival (the goal reached, as a PoseStamped).
GOAL_REACHED = "goal_reached"
INITIAL_POSE = "initialpose"
WORLD_MARKERS = "world_markers"
#: Absolute, as every ROS tool expects them there.
DIAGNOSTICS = "/diagnostics"
#: Private (``~/``): the node's own name is part of the service's.
RESET_SERVICE = "~/reset"
RELOAD_SERVICE = "~/reload"
#: The default node names, and the services as a caller in the same namespace names them.
SIM_NODE_NAME = "sim_node"
AVOIDANCE_NODE_NAME = "avoidance"
SIM_RESET = f"{SIM_NODE_NAME}/reset"
AVOIDANCE_RELOAD = f"{AVOIDANCE_NODE_NAME}/reload"

BASE_FRAME = "base_link"
ODOM_FRAME = "odom"
MAP_FRAME = "map"

RANGE_TYPE = "sensor_msgs/msg/Range"
TWIST_TYPE = "geometry_msgs/msg/Twist"
TWIST_STAMPED_TYPE = "geometry_msgs/msg/TwistStamped"
LASER_SCAN_TYPE = "sensor_msgs/msg/LaserScan"
ODOM_TYPE = "nav_msgs/msg/Odometry"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
POSE_STAMPED_TYPE = "geometry_msgs/msg/PoseStamped"
POSE_COV_TYPE = "geometry_msgs/msg/PoseWithCovarianceStamped"
MARKER_ARRAY_TYPE = "visualization_msgs/msg/MarkerArray"

#: What a demonstration recording holds by default: the sonars, the commands, odometry and
#: the clock of a simulation (absent on a real robot; recorded as ros2 bag record -a would).
DEFAULT_RECORD_TOPICS: tuple[str, ...] = (*SONAR_TOPICS, CMD_VEL, ODOM, CLOCK)


def sonar_index_of_topic(topic: str) -> int | None:
    """1-based sonar index of a topic name ending in ``sonar/sNN`` (any namespace), else None."""
    head, sep, tail = topic.rpartition("sonar/s")
    if not sep or (head and not head.endswith("/")) or len(tail) != 2 or not tail.isdigit():
        return None
    k = int(tail)
    return k if 1 <= k <= SONAR_COUNT else None
