"""`ros2 run fuzzy_avoid trainer`: not built yet."""

from __future__ import annotations

from collections.abc import Sequence

from fuzzy_avoid.node_support import NodeSpec, not_built_yet

SPEC = NodeSpec(
    executable="trainer",
    node_name="trainer",
    summary="supervised learning from bags, then on-line reinforcement learning against sim_node",
)


def main(argv: Sequence[str] | None = None) -> int:
    return not_built_yet(SPEC, argv)


if __name__ == "__main__":
    raise SystemExit(main())
