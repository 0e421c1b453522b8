"""`ros2 run fuzzy_avoid teleop`: keyboard teleop and demonstration recording (not built yet)."""

from __future__ import annotations

from collections.abc import Sequence

from fuzzy_avoid.node_support import NodeSpec, not_built_yet

SPEC = NodeSpec(
    executable="teleop",
    node_name="teleop",
    summary="keyboard teleoperation that records operator demonstrations to MCAP bags",
)


def main(argv: Sequence[str] | None = None) -> int:
    return not_built_yet(SPEC, argv)
