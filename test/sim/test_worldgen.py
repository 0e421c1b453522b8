"""Generated worlds (sim_node.worldgen): valid World objects, one world per seed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim_node.world import World, load_world
from sim_node.worldgen import FEATURES, generate_world, world_document, write_world


def test_a_seed_is_one_valid_world() -> None:
    a, b = generate_world(5), generate_world(5)
    assert isinstance(a, World)
    assert np.array_equal(a.segments, b.segments) and np.array_equal(a.circles, b.circles)
    assert a.start("start") == b.start("start")
    c = generate_world(6)
    assert a.segments.shape != c.segments.shape or not np.array_equal(a.segments, c.segments)
    # the start leaves the generator's clearance
    assert a.distance_to_obstacles(np.asarray(a.start("start"))[:2])[0] > 0.4


def test_written_worlds_load_back_identically(tmp_path: Path) -> None:
    path = write_world(11, tmp_path / "gen11.yaml")
    loaded = load_world(path)
    made = generate_world(11, name="gen11")
    assert np.array_equal(loaded.segments, made.segments)
    assert np.array_equal(loaded.circles, made.circles)
    assert loaded.starts == made.starts


def test_the_generator_draws_every_kind_of_obstacle() -> None:
    docs = [world_document(s) for s in range(30)]
    assert any("circles" in d for d in docs) and any("polygons" in d for d in docs)
    walls = [w for d in docs for w in d.get("walls", [])]
    assert any(len(w) == 2 for w in walls)  # segments, corridor sides, partitions
    assert any(len(w) == 4 for w in walls)  # dead ends (a U of three walls)
    sizes = {(d["bounds"][2], d["bounds"][3]) for d in docs}
    assert len(sizes) == 30
    assert set(FEATURES) == {"circle", "box", "wall", "corridor", "dead_end"}
