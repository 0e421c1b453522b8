"""`ros2 run fuzzy_avoid avoidance`: not built yet."""

from __future__ import annotations

from collections.abc import Sequence

from fuzzy_avoid.node_support import NodeSpec, not_built_yet

SPEC = NodeSpec(
    executable="avoidance",
    node_name="avoidance",
    summary="drop-in fuzzy obstacle avoidance: 24 sonars in, cmd_vel out",
)


def main(argv: Sequence[str] | None = None) -> int:
    return not_built_yet(SPEC, argv)


if __name__ == "__main__":
    raise SystemExit(main())
