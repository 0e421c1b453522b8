"""The safety layer's point sets (fuzzy_avoid.core.point_cloud): nothing in reach is left out."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_avoid.core.free_path import bridge_points, echo_points, point_contacts
from fuzzy_avoid.core.point_cloud import (
    Cloud,
    EchoMemory,
    arcs,
    arcs_within,
    bridges_within,
    pack,
    sonar_mask,
)
from fuzzy_avoid.core.sonar_filter import rep117_ordered

RADIUS = 0.22


def random_scans(rng: np.random.Generator, n: int) -> np.ndarray:
    kind = rng.random((n, 24))
    values = rng.uniform(0.05, 2.3, (n, 24))
    out = np.where(kind < 0.6, values, np.where(kind < 0.85, np.inf,
                                                np.where(kind < 0.95, -np.inf, np.nan)))
    return rep117_ordered(out)


def _as_sets(cloud: Cloud) -> list[set[complex]]:
    return [{complex(p) for p in row if not np.isnan(p.real)} for row in cloud.points]


@pytest.mark.parametrize("seed", range(5))
def test_every_point_within_reach_is_kept(seed: int) -> None:
    """The pruned arcs and bridges hold every point of the full ring closer than the reach
    -- the very same complex numbers, so decisions on them are the full ring's."""
    rng = np.random.default_rng(seed)
    clean = random_scans(rng, 300)
    reach = rng.uniform(0.2, 2.5, 300)
    for full, pruned in ((echo_points(clean), arcs_within(clean, reach)),
                         (bridge_points(clean, 2 * RADIUS),
                          bridges_within(clean, 2 * RADIUS, reach))):
        kept = _as_sets(pruned)
        for i, row in enumerate(full):
            near = {complex(p) for p in row if np.abs(p) < reach[i]}
            assert near <= kept[i], i
            assert kept[i] <= {complex(p) for p in row if not np.isnan(p.real)}


def test_a_point_beyond_the_reach_is_never_touched_before_it() -> None:
    """The bound the pruning rests on: a disc of radius r touches a point q outside it only
    after moving at least |q| - r, in any direction (the reach always exceeds r)."""
    rng = np.random.default_rng(3)
    pts = rng.normal(0, 1.0, (200, 50)) + 1j * rng.normal(0, 1.0, (200, 50))
    s = point_contacts(pts, rng.uniform(-np.pi, np.pi, 200), RADIUS)
    outside = np.abs(pts) >= RADIUS
    assert np.all(s[outside] >= np.abs(pts[outside]) - RADIUS - 1e-12)
    assert np.isfinite(s[outside]).any()  # the test sees real contacts


def test_memory_moves_every_point_as_the_full_ring_did() -> None:
    """Carried by the motion, the kept near points are bit for bit the full-ring memory's."""
    rng = np.random.default_rng(5)
    n, steps = 40, 3
    mem = EchoMemory(n, steps, 0.6)
    dense = np.full((n, 24 * 7 * steps), np.nan + 0j)
    for _ in range(6):
        motion = np.c_[rng.uniform(-0.1, 0.1, (n, 2)), rng.uniform(-0.5, 0.5, n)]
        mem.move(motion)
        shift = motion[:, 0] + 1j * motion[:, 1]
        dense = (dense - shift[:, None]) * np.exp(-1j * motion[:, 2])[:, None]
        clean = random_scans(rng, n)
        usable = clean >= 0.1
        mem.add(clean, usable)
        near = np.repeat(usable & (clean <= 0.6), 7, axis=1)
        dense = np.concatenate([np.where(near, echo_points(clean), np.nan + 0j),
                                dense[:, :-24 * 7]], axis=1)
        full = Cloud(dense, np.zeros(dense.shape, dtype=np.int32))
        assert _as_sets(mem.cloud()) == _as_sets(full)
    mem.reset([0, 3])
    assert not _as_sets(mem.cloud())[0] and not _as_sets(mem.cloud())[3]
    mem.keep(np.array([5, 1]))
    assert mem.n == 2 and _as_sets(mem.cloud())[0] == _as_sets(full)[5]


def test_points_carry_their_sonars() -> None:
    clean = np.full((1, 24), np.inf)
    clean[0, 7] = 0.4  # s08
    cloud = arcs(clean, np.ones((1, 24), dtype=bool))
    assert sonar_mask(cloud.bits_where(~np.isnan(cloud.points.real)))[0].nonzero()[0].tolist() \
        == [7]
    clean[0, 8] = 0.4  # s09 beside it: a bridge joins the two arcs
    bridges = bridges_within(clean, 2 * RADIUS)
    assert sonar_mask(bridges.bits_where(~np.isnan(bridges.points.real)))[0].nonzero()[0] \
        .tolist() == [7, 8]


def test_pack_puts_each_robots_points_first() -> None:
    cloud = pack(np.array([0, 0, 2]), 3, np.array([1 + 1j, 2, 3j]),
                 np.array([1, 2, 4], dtype=np.int32))
    assert cloud.points.shape == (3, 2)
    assert cloud.points[0].tolist() == [1 + 1j, 2] and np.isnan(cloud.points[1].real).all()
    assert cloud.points[2, 0] == 3j and cloud.sonars[2].tolist() == [4, 0]
    assert Cloud.empty(2).within(np.ones(2)).points.shape == (2, 0)
