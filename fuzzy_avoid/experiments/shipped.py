"""The demonstration bags shipped with the package: what the experiments learn from when
no bags are given (table3's on-line training, the supervised start of the RL experiments)."""

from __future__ import annotations

import sys
from pathlib import Path


def shipped_bags() -> list[Path]:
    """The shipped demonstration bags: ``bags/`` of a checkout, or ``share/fuzzy_avoid/bags``
    of an installation (the first that holds any).  A bag is a directory with
    ``metadata.yaml`` or ``.mcap`` files, or a bare ``.mcap`` file; sorted by name."""
    here = Path(__file__).resolve().parents[2]
    for root in (here / "bags", Path(sys.prefix) / "share" / "fuzzy_avoid" / "bags"):
        if not root.is_dir():
            continue
        found = sorted(p for p in root.iterdir() if is_bag(p))
        if found:
            return found
    return []


def is_bag(path: Path) -> bool:
    """A rosbag2 directory (metadata.yaml or .mcap files inside) or a bare .mcap file."""
    if path.is_dir():
        return (path / "metadata.yaml").is_file() or any(path.glob("*.mcap"))
    return path.is_file() and path.suffix == ".mcap"


__all__ = ["is_bag", "shipped_bags"]
