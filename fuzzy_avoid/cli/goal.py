"""`fuzzy-avoid goal X Y`: send the avoidance node a goal without writing code (or ros2 CLI)."""

from __future__ import annotations

import argparse
import math
import sys

from fuzzy_avoid.core.interfaces import GOAL_POSE, MAP_FRAME


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "goal",
        help="send one navigation goal (geometry_msgs/PoseStamped) on goal_pose",
        description="Publish one geometry_msgs/PoseStamped goal, as RViz's '2D Goal Pose' "
        "or `ros2 topic pub --once` would: waits for a subscriber (the avoidance node) up "
        "to --timeout seconds, then for its acknowledgement, and says if there is none "
        "(exit 1). Uses the exported ROS_DOMAIN_ID and discovery range.",
    )
    p.add_argument("x", type=float, help="goal x (m) in --frame")
    p.add_argument("y", type=float, help="goal y (m) in --frame")
    p.add_argument("--yaw", type=float, default=0.0,
                   help="goal heading in degrees (default 0; the navigator ignores it)")
    p.add_argument("--frame", default=MAP_FRAME, help=f"frame_id (default {MAP_FRAME})")
    p.add_argument("--topic", default=GOAL_POSE,
                   help=f"topic (default {GOAL_POSE}, relative: e.g. /robot1/goal_pose)")
    p.add_argument("--timeout", type=float, default=10.0,
                   help="seconds to wait for a subscriber and its acknowledgement (10)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from fuzzy_avoid.ros.send_goal import send_goal

    sent = send_goal(args.x, args.y, yaw=math.radians(args.yaw), frame=args.frame,
                     topic=args.topic, timeout=args.timeout)
    print(f"goal ({args.x:g}, {args.y:g}) in {args.frame} sent on {sent.topic} to "
          f"{sent.subscribers} subscriber{'s' * (sent.subscribers != 1)}", file=sys.stderr)
    return 0
