"""One robot's navigation state between decisions: goal, pose, arrival, path travelled.

The avoidance node holds one :class:`GoalTracker`; ROS only brings it poses (``odom``) and
goals (``goal_pose``) and publishes what it decides.  :meth:`GoalTracker.pursuit` says what
the decision step (:mod:`fuzzy_avoid.core.decision`, whose navigator is
:func:`fuzzy_avoid.core.navigator.navigate`) is to do this step: without a goal, no goal (the
avoidance command passes through); with one, the pose and the goal, until the robot is
within the goal tolerance (:meth:`GoalTracker.reached`), after which it is held stopped
until the next goal.  A goal without a recent pose holds the robot too: steering at a goal
from a stale pose is steering blind.  :meth:`GoalTracker.decide` is the navigator alone,
for a caller without the step.

Goals come from whoever publishes on ``goal_pose``, at any rate: a goal that is not finite
or lies beyond :data:`MAX_GOAL_DISTANCE` of its frame's origin is refused (no robot drives
to it), and :meth:`GoalTracker.goal_log_due` lets the node log a goal at most once per
:data:`GOAL_LOG_PERIOD`, counting the ones it did not log.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from fuzzy_avoid.core.interfaces import MAP_FRAME, ODOM_FRAME
from fuzzy_avoid.core.navigator import NavigatorParams, navigate

#: Farthest a goal may lie from its frame's origin, metres; beyond it it is garbage.
MAX_GOAL_DISTANCE = 1e6
#: Seconds between two goals logged by the node (the others are counted).
GOAL_LOG_PERIOD = 1.0


@dataclass(frozen=True)
class Pursuit:
    """What the tracker asks of one decision step.

    ``pose`` (x, y, yaw) and ``goal`` (x, y) to navigate with, both None without a goal
    to pursue; ``hold``: stop the robot (arrived, or a goal without a recent pose);
    ``problem`` says why it is held when that is a fault (no pose).
    """

    pose: tuple[float, float, float] | None = None
    goal: tuple[float, float] | None = None
    hold: bool = False
    problem: str | None = None


@dataclass(frozen=True)
class Decision:
    """What the tracker makes of one avoidance command.

    ``speed`` (m/s) and ``steer`` (rad per step) to send; ``arrived`` is True exactly at
    the decision that reached the goal; ``problem`` says why the robot is held (no pose).
    """

    speed: float
    steer: float
    arrived: bool = False
    problem: str | None = None


class GoalTracker:
    """Goal and pose of one robot; see the module docstring."""

    def __init__(self, params: NavigatorParams, pose_timeout: float) -> None:
        self.params = params
        self.pose_timeout = pose_timeout
        self.goal: tuple[float, float] | None = None
        self.goal_frame = ""
        self.arrived = False
        self.pose: tuple[float, float, float] | None = None
        self.pose_time = -math.inf
        self.odom_frame = ""
        self.started = 0.0
        self.path = 0.0
        self._last_xy: tuple[float, float] | None = None
        self._logged_at = -math.inf
        self._unlogged = 0

    # -- inputs -------------------------------------------------------------------------

    def set_pose(self, x: float, y: float, yaw: float, frame: str, now: float) -> bool:
        """A new pose at time ``now``; False (and ignored) when it is not finite.

        While a goal is pursued, the path length grows by the distance from the last pose.
        """
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            return False
        self.pose = (x, y, yaw)
        self.pose_time = now
        self.odom_frame = frame
        if self.goal is not None and not self.arrived:
            if self._last_xy is not None:
                self.path += math.hypot(x - self._last_xy[0], y - self._last_xy[1])
            self._last_xy = (x, y)
        return True

    def goal_frames(self) -> tuple[str, ...]:
        """The frames a goal is accepted in: none given, the map, or odometry's own."""
        return ("", MAP_FRAME, self.odom_frame or ODOM_FRAME)

    def set_goal(self, x: float, y: float, frame: str, now: float) -> str | None:
        """Pursue a new goal from ``now``; returns why it was refused, or None."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return "a goal with non-finite position"
        if math.hypot(x, y) > MAX_GOAL_DISTANCE:
            return (f"a goal at ({x:.6g}, {y:.6g}), beyond {MAX_GOAL_DISTANCE:g} m of the "
                    "frame's origin (MAX_GOAL_DISTANCE)")
        if frame not in self.goal_frames():
            return (f"a goal in frame '{frame}': give it in the odometry frame "
                    f"('{self.odom_frame or ODOM_FRAME}') or '{MAP_FRAME}' (taken "
                    "to coincide with odometry, as in the simulator)")
        self.goal = (x, y)
        self.goal_frame = frame
        self.arrived = False
        self.started = now
        self.path = 0.0
        self._last_xy = None if self.pose is None else (self.pose[0], self.pose[1])
        return None

    def goal_log_due(self, now: float) -> int | None:
        """After a goal was set at ``now``: None when it should not be logged (one was
        logged less than :data:`GOAL_LOG_PERIOD` ago), else how many goals were set since
        the last one logged and not logged themselves."""
        if now - self._logged_at < GOAL_LOG_PERIOD:
            self._unlogged += 1
            return None
        skipped, self._unlogged, self._logged_at = self._unlogged, 0, now
        return skipped

    # -- the decision ---------------------------------------------------------------------

    def pursuit(self, now: float) -> Pursuit:
        """What the decision step at time ``now`` is to do (see :class:`Pursuit`)."""
        if self.goal is None:
            return Pursuit()
        if self.arrived:
            return Pursuit(hold=True)
        if self.pose is None or now - self.pose_time > self.pose_timeout:
            return Pursuit(hold=True, problem="a goal is set but odom is missing or stale")
        return Pursuit(pose=self.pose, goal=self.goal)

    def reached(self) -> None:
        """The step found the robot within the goal tolerance: hold it until a new goal."""
        self.arrived = True

    def decide(self, ranges: Sequence[float], speed: float, steer: float,
               now: float) -> Decision:
        """Fuse the avoidance command (``speed``, ``steer``) for the scan ``ranges``."""
        target = self.pursuit(now)
        if target.pose is None or target.goal is None:
            if target.hold:
                return Decision(0.0, 0.0, problem=target.problem)
            return Decision(speed, steer)
        cmd = navigate([target.pose], [target.goal], [ranges], [speed], [steer], self.params)
        if bool(cmd.arrived[0]):
            self.reached()
            return Decision(0.0, 0.0, arrived=True)
        return Decision(float(cmd.speed[0]), float(cmd.steer[0]))


__all__ = ["GOAL_LOG_PERIOD", "MAX_GOAL_DISTANCE", "Decision", "GoalTracker", "Pursuit"]
