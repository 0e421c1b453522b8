"""`ros2 run fuzzy_avoid sim_node`: the simulator as a ROS node (not built yet)."""

from __future__ import annotations

from collections.abc import Sequence

from fuzzy_avoid.node_support import NodeSpec, not_built_yet

SPEC = NodeSpec(
    executable="sim_node",
    node_name="sim_node",
    summary="2-D simulator of the paper's 24-sonar robot (sonar/sNN, odom, clock; cmd_vel in)",
)


def main(argv: Sequence[str] | None = None) -> int:
    return not_built_yet(SPEC, argv)
