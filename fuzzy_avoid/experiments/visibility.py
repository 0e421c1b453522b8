"""Shortest paths for the disc robot among a world's obstacles (visibility / tangent graph).

The paper measures the navigator's path against "the visibility graph method [35]"
(§VI-B).  For a point robot that graph joins obstacle vertices; for our disc robot of
radius R_v we plan for its centre in the *configuration space*: every obstacle grown by
the clearance rho = R_v + margin.  Grown obstacles have round boundaries, so the exact
shortest path is made of straight tangent segments and circular arcs (the "tangent
visibility graph"):

* a circle obstacle (c, r) grows into the disc (c, r + rho);
* a segment (a wall or a polygon edge) grows into a capsule, whose round ends are discs of
  radius rho around the segment's end points; the straight sides of a capsule are bitangents
  of those two discs, so every grown obstacle's convex boundary consists of arcs of
  such discs and tangents between them;
* polygons' interiors are forbidden too (a path cannot cross a closed polygon).

Graph nodes are the tangent points of every free bitangent between two discs and of the
tangents from start and goal to each disc; edges are those free tangent segments (plus the
direct start-goal segment) and the free arcs joining consecutive tangent points on the same
disc.  "Free" means every point is at distance >= rho from every obstacle (segments and
circles) and outside every polygon, checked exactly for segments and by dense sampling
(<= 1 cm) for arcs.  Dijkstra then gives the shortest path; its length is exact up to
floating point (the arc check is the only sampled part and does not change lengths).

``DEFAULT_MARGIN`` (2 cm) is the margin: the shortest path keeps 2 cm between the robot's
rim and the obstacles, which is what a real robot needs at the least and keeps the planner
away from tangencies that are exact to the last bit.  It is recorded with every result.

Everything here is numpy; a world is read duck-typed (``segments``, ``circles``,
``polygons``, ``bounds``), so the module does not depend on the simulator package.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from fuzzy_avoid.errors import PlanningError

FloatArray = NDArray[np.float64]

#: Extra clearance beyond R_v (m) used for the shortest path; see the module docstring.
DEFAULT_MARGIN = 0.02
#: Tolerance (m) of the freedom tests: tangents touch their own discs exactly.
_EPS = 1e-7
#: Arc sampling step (m) for the freedom test of arcs.
_ARC_STEP = 0.01


@dataclass(frozen=True)
class Obstacles:
    """Obstacles as arrays: ``segments`` (M, 4) [x1, y1, x2, y2], ``circles`` (C, 3)
    [cx, cy, r], ``polygons`` list of (K, 2) vertex arrays (closed implicitly)."""

    segments: FloatArray
    circles: FloatArray
    polygons: tuple[FloatArray, ...] = ()

    @staticmethod
    def from_world(world: Any) -> Obstacles:
        """From a :class:`sim_node.world.World` (or anything with the same fields).

        Polygon edges are added to the segments if the world did not already list them.
        """
        segs = np.asarray(getattr(world, "segments", np.zeros((0, 4))), dtype=np.float64)
        segs = segs.reshape(-1, 4)
        circles = np.asarray(getattr(world, "circles", np.zeros((0, 3))), dtype=np.float64)
        polys = tuple(np.asarray(p, dtype=np.float64).reshape(-1, 2)
                      for p in getattr(world, "polygons", ()) or ())
        edges = [np.hstack([p, np.roll(p, -1, axis=0)]) for p in polys if len(p) >= 2]
        if edges:
            segs = _unique_segments(np.vstack([segs, *edges]))
        return Obstacles(segments=segs, circles=circles.reshape(-1, 3), polygons=polys)


def _unique_segments(segs: FloatArray) -> FloatArray:
    """Drop duplicate segments (either orientation), rounded to 1 µm."""
    swap = (segs[:, 0] > segs[:, 2]) | ((segs[:, 0] == segs[:, 2]) & (segs[:, 1] > segs[:, 3]))
    canon = np.where(swap[:, None], segs[:, [2, 3, 0, 1]], segs)
    _, idx = np.unique(np.round(canon, 6), axis=0, return_index=True)
    return segs[np.sort(idx)]


# --------------------------------------------------------------------------- geometry


def point_segment_distance(p: FloatArray, segs: FloatArray) -> FloatArray:
    """Distances (N, M) from points p (N, 2) to segments (M, 4)."""
    a = segs[None, :, 0:2]
    ab = segs[None, :, 2:4] - a
    ap = p[:, None, :] - a
    den = np.maximum((ab * ab).sum(-1), 1e-300)
    t = np.clip((ap * ab).sum(-1) / den, 0.0, 1.0)
    diff = ap - t[..., None] * ab
    return np.sqrt((diff * diff).sum(-1))


def _seg_point_dist(p0: FloatArray, p1: FloatArray, q: FloatArray) -> FloatArray:
    """Distance from points q to segments p0-p1, all broadcast to a common shape (..., 2)."""
    d = p1 - p0
    den = np.maximum((d * d).sum(-1), 1e-300)
    t = np.clip(((q - p0) * d).sum(-1) / den, 0.0, 1.0)
    diff = q - (p0 + t[..., None] * d)
    return np.sqrt((diff * diff).sum(-1))


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def segment_segment_distance(p0: FloatArray, p1: FloatArray, q0: FloatArray,
                             q1: FloatArray) -> FloatArray:
    """Distances between segments p0-p1 and q0-q1 (broadcast, (..., 2) each); 0 if they cross."""
    d = np.minimum(
        np.minimum(_seg_point_dist(p0, p1, q0), _seg_point_dist(p0, p1, q1)),
        np.minimum(_seg_point_dist(q0, q1, p0), _seg_point_dist(q0, q1, p1)),
    )
    r = p1 - p0
    s = q1 - q0
    o1 = _cross(r, q0 - p0)
    o2 = _cross(r, q1 - p0)
    o3 = _cross(s, p0 - q0)
    o4 = _cross(s, p1 - q0)
    crosses = (o1 * o2 < 0) & (o3 * o4 < 0)
    return np.where(crosses, 0.0, d)


def points_in_polygon(points: FloatArray, poly: FloatArray) -> NDArray[np.bool_]:
    """Even-odd test: which of ``points`` (N, 2) lie inside ``poly`` (K, 2)."""
    x = points[:, 0:1]
    y = points[:, 1:2]
    xi, yi = poly[None, :, 0], poly[None, :, 1]
    xj, yj = np.roll(poly[:, 0], 1)[None, :], np.roll(poly[:, 1], 1)[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        hit = ((yi > y) != (yj > y)) & (x < (xj - xi) * (y - yi) / (yj - yi) + xi)
    return np.asarray(hit.sum(axis=1) % 2 == 1)


# --------------------------------------------------------------------------- planner


@dataclass(frozen=True)
class ShortestPath:
    """A planned path: ``length`` (m), ``points`` (K, 2) a polyline through it (arcs sampled
    every <= 1 cm, exact corners otherwise), ``clearance`` rho (m) it was planned with."""

    length: float
    points: FloatArray
    clearance: float
    start: tuple[float, float] = (0.0, 0.0)
    goal: tuple[float, float] = (0.0, 0.0)
    nodes: int = 0
    edges: int = 0
    meta: dict[str, Any] = field(default_factory=dict)

    def length_to_region(self, radius: float) -> float:
        """Length along the path until it first comes within ``radius`` of its goal.

        A robot that stops within a goal tolerance has travelled to the edge of that disc,
        not to its centre; this is the matching shortest length.  When the path's last
        straight segment is at least ``radius`` long (the goal is that far from every grown
        obstacle) it is exactly ``length - radius`` and it is the shortest path to the disc.
        """
        if radius <= 0 or len(self.points) < 2:
            return self.length
        g = np.asarray(self.goal, dtype=np.float64)
        pts = self.points
        seg = np.diff(pts, axis=0)
        seg_len = np.hypot(seg[:, 0], seg[:, 1])
        # Scaling: the sampled polyline is slightly shorter than the exact arcs; measure the
        # remainder on the polyline and subtract it from the exact length.
        dist = np.hypot(pts[:, 0] - g[0], pts[:, 1] - g[1])
        inside = np.flatnonzero(dist <= radius)
        first = int(inside[0]) if len(inside) else len(pts) - 1
        if first == 0:
            return 0.0
        a, b = pts[first - 1], pts[first]
        # point on segment a-b at distance radius from g (the entry into the disc)
        d = b - a
        f = a - g
        qa, qb, qc = float(d @ d), 2.0 * float(f @ d), float(f @ f) - radius * radius
        disc = max(0.0, qb * qb - 4.0 * qa * qc)
        t = min(1.0, max(0.0, (-qb - math.sqrt(disc)) / (2.0 * qa))) if qa > 0 else 1.0
        remainder = (1.0 - t) * float(seg_len[first - 1]) + float(seg_len[first:].sum())
        return max(0.0, self.length - remainder)

    def deviation(self, xy: ArrayLike) -> FloatArray:
        """Distance of each position ``xy`` (N, 2) from the path (d_ae of §VI-B)."""
        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if len(self.points) < 2:
            return np.hypot(*(pts - self.points[0]).T)
        segs = np.hstack([self.points[:-1], self.points[1:]])
        out = np.empty(len(pts))
        for start in range(0, len(pts), 512):
            out[start:start + 512] = point_segment_distance(pts[start:start + 512], segs).min(1)
        return out


class _Checker:
    """Freedom tests against the grown obstacles (distance >= rho, outside polygons)."""

    def __init__(self, obstacles: Obstacles, rho: float) -> None:
        self.segs = obstacles.segments
        self.circles = obstacles.circles
        self.polys = obstacles.polygons
        self.rho = rho

    def points_free(self, pts: FloatArray) -> NDArray[np.bool_]:
        ok = np.ones(len(pts), dtype=bool)
        if len(self.segs):
            ok &= point_segment_distance(pts, self.segs).min(axis=1) >= self.rho - _EPS
        if len(self.circles):
            dc = np.hypot(pts[:, None, 0] - self.circles[None, :, 0],
                          pts[:, None, 1] - self.circles[None, :, 1]) - self.circles[None, :, 2]
            ok &= dc.min(axis=1) >= self.rho - _EPS
        for poly in self.polys:
            if len(poly) >= 3:
                ok &= ~points_in_polygon(pts, poly)
        return ok

    def segments_free(self, a: FloatArray, b: FloatArray) -> NDArray[np.bool_]:
        """Which segments a[i]-b[i] (N, 2 each) are free."""
        n = len(a)
        ok = np.ones(n, dtype=bool)
        chunk = max(1, 200_000 // max(1, len(self.segs) + len(self.circles)))
        for s in range(0, n, chunk):
            aa, bb = a[s:s + chunk, None, :], b[s:s + chunk, None, :]
            good = np.ones(len(aa), dtype=bool)
            if len(self.segs):
                d = segment_segment_distance(aa, bb, self.segs[None, :, 0:2],
                                             self.segs[None, :, 2:4])
                good &= d.min(axis=1) >= self.rho - _EPS
            if len(self.circles):
                dc = _seg_point_dist(aa, bb, self.circles[None, :, 0:2]) - self.circles[None, :, 2]
                good &= dc.min(axis=1) >= self.rho - _EPS
            ok[s:s + chunk] = good
        if self.polys:
            # A segment that keeps rho from every edge is wholly inside or outside each
            # polygon: its midpoint decides.
            mid = 0.5 * (a + b)
            for poly in self.polys:
                if len(poly) >= 3:
                    ok &= ~points_in_polygon(mid, poly)
        return ok


def _discs(obstacles: Obstacles, rho: float) -> FloatArray:
    """The discs (D, 3) whose arcs make up the grown obstacles' boundaries."""
    out = [np.column_stack([obstacles.circles[:, :2], obstacles.circles[:, 2] + rho])]
    if len(obstacles.segments):
        ends = np.vstack([obstacles.segments[:, 0:2], obstacles.segments[:, 2:4]])
        ends = np.unique(np.round(ends, 9), axis=0)
        out.append(np.column_stack([ends, np.full(len(ends), rho)]))
    return np.vstack(out) if out else np.zeros((0, 3))


def _bitangents(c1: FloatArray, r1: float, c2: FloatArray, r2: float
                ) -> list[tuple[FloatArray, FloatArray]]:
    """Tangent segments (point on circle 1, point on circle 2) between two circles."""
    out: list[tuple[FloatArray, FloatArray]] = []
    d = c2 - c1
    dist = math.hypot(d[0], d[1])
    if dist < 1e-12:
        return out
    u = d / dist
    perp = np.array([-u[1], u[0]])
    for sign_r in (1.0, -1.0):  # +1: external (same side), -1: internal (cross)
        rr = r1 - sign_r * r2
        cos_a = rr / dist
        if abs(cos_a) > 1.0:
            continue
        sin_a = math.sqrt(max(0.0, 1.0 - cos_a * cos_a))
        for side in (1.0, -1.0):
            n = cos_a * u + side * sin_a * perp
            out.append((c1 + r1 * n, c2 + sign_r * r2 * n))
    return out


def _point_tangents(p: FloatArray, c: FloatArray, r: float) -> list[FloatArray]:
    """Tangent points on circle (c, r) seen from p (empty if p is inside)."""
    d = p - c
    dist = math.hypot(d[0], d[1])
    if dist <= r:
        return []
    base = math.atan2(d[1], d[0])
    half = math.acos(r / dist)
    return [c + r * np.array([math.cos(base + s * half), math.sin(base + s * half)])
            for s in (1.0, -1.0)]


def shortest_path(obstacles: Obstacles, start: Sequence[float], goal: Sequence[float], *,
                  robot_radius: float = ROBOT_RADIUS, margin: float = DEFAULT_MARGIN
                  ) -> ShortestPath:
    """Shortest collision-free path of the robot's centre from ``start`` to ``goal``.

    Raises :class:`PlanningError` when start or goal is closer than R_v + margin to an
    obstacle, or when no path exists.
    """
    rho = robot_radius + margin
    chk = _Checker(obstacles, rho)
    s = np.asarray(start, dtype=np.float64)[:2]
    g = np.asarray(goal, dtype=np.float64)[:2]
    ends_ok = chk.points_free(np.vstack([s, g]))
    for name, pt, ok in (("start", s, ends_ok[0]), ("goal", g, ends_ok[1])):
        if not ok:
            raise PlanningError(
                f"{name} ({pt[0]:.3f}, {pt[1]:.3f}) is closer than R_v + margin = {rho:.3f} m "
                "to an obstacle"
            )
    meta = {"robot_radius": robot_radius, "margin": margin}
    if chk.segments_free(s[None], g[None])[0]:
        length = float(np.hypot(*(g - s)))
        return ShortestPath(length, np.vstack([s, g]), rho, (float(s[0]), float(s[1])),
                            (float(g[0]), float(g[1])), 2, 1, meta)

    discs = _discs(obstacles, rho)
    a, b, da, db = _free_tangents(chk, discs, s, g)
    graph = _Graph(s, g)
    for pa, pb, ia, ib in zip(a, b, da, db, strict=True):
        u = 0 if ia == -1 else 1 if ia == -2 else graph.node(pa, int(ia))
        v = graph.node(pb, int(ib))
        graph.link(u, v, float(np.hypot(*(pb - pa))))
    graph.add_arcs(chk, discs)
    dist, prev = _dijkstra(graph.adj, 0)
    if not math.isfinite(dist.get(1, math.inf)):
        raise PlanningError(
            f"no collision-free path from ({s[0]:.3f}, {s[1]:.3f}) to ({g[0]:.3f}, {g[1]:.3f}) "
            f"with clearance {rho:.3f} m"
        )
    return ShortestPath(float(dist[1]), graph.polyline(prev, discs), rho,
                        (float(s[0]), float(s[1])), (float(g[0]), float(g[1])),
                        len(graph.xy), len(graph.edges), meta)


def _free_tangents(chk: _Checker, discs: FloatArray, s: FloatArray, g: FloatArray
                   ) -> tuple[FloatArray, FloatArray, NDArray[np.int64], NDArray[np.int64]]:
    """The free tangent segments: end points a, b (K, 2) and the disc of each end (-1 for
    the start, -2 for the goal)."""
    cand_a: list[FloatArray] = []
    cand_b: list[FloatArray] = []
    cand_da: list[int] = []
    cand_db: list[int] = []
    for i in range(len(discs)):
        ci, ri = discs[i, :2], float(discs[i, 2])
        for j in range(i + 1, len(discs)):
            for pa, pb in _bitangents(ci, ri, discs[j, :2], float(discs[j, 2])):
                cand_a.append(pa)
                cand_b.append(pb)
                cand_da.append(i)
                cand_db.append(j)
        for tag, pt in ((-1, s), (-2, g)):
            for pb in _point_tangents(pt, ci, ri):
                cand_a.append(pt)
                cand_b.append(pb)
                cand_da.append(tag)
                cand_db.append(i)
    if not cand_a:
        raise PlanningError("no path: no tangent segments between the obstacles")
    a = np.array(cand_a)
    b = np.array(cand_b)
    da = np.array(cand_da)
    db = np.array(cand_db)
    # Tangent points must themselves be free (a point on one grown disc may lie in another).
    ok = chk.points_free(b) & ((da < 0) | chk.points_free(a))
    ok[ok] = chk.segments_free(a[ok], b[ok])
    return a[ok], b[ok], da[ok], db[ok]


class _Graph:
    """The tangent graph: node 0 = start, 1 = goal, then one per tangent point on a disc.
    Edges are kept in a table so that the path can be rebuilt with its arcs."""

    def __init__(self, s: FloatArray, g: FloatArray) -> None:
        self.xy: list[FloatArray] = [s, g]
        self.disc: list[int] = [-1, -2]
        self.adj: list[list[tuple[int, float, int]]] = [[], []]
        self.edges: list[tuple[int, int, float, tuple[int, float, float] | None]] = []

    def node(self, xy: FloatArray, disc: int) -> int:
        self.xy.append(xy)
        self.disc.append(disc)
        self.adj.append([])
        return len(self.xy) - 1

    def link(self, u: int, v: int, w: float,
             arc: tuple[int, float, float] | None = None) -> None:
        e = len(self.edges)
        self.edges.append((u, v, w, arc))
        self.adj[u].append((v, w, e))
        self.adj[v].append((u, w, e))

    def add_arcs(self, chk: _Checker, discs: FloatArray) -> None:
        """Free arcs between consecutive tangent points on each disc (ccw from u to v)."""
        disc_arr = np.array(self.disc)
        xy_arr = np.array(self.xy)
        for k in range(len(discs)):
            members = np.nonzero(disc_arr == k)[0]
            if len(members) < 2:
                continue
            c, r = discs[k, :2], float(discs[k, 2])
            ang = np.arctan2(xy_arr[members, 1] - c[1], xy_arr[members, 0] - c[0])
            order = np.argsort(ang)
            members, ang = members[order], ang[order]
            m = len(members)
            for t in range(m):
                u, v = int(members[t]), int(members[(t + 1) % m])
                a0 = float(ang[t])
                span = (float(ang[(t + 1) % m]) - a0) % (2.0 * math.pi)
                if span < 1e-12:
                    self.link(u, v, 0.0)
                    continue
                pts = _arc_points(c, r, a0, span)
                if chk.points_free(pts[1:-1]).all():
                    self.link(u, v, r * span, (k, a0, span))

    def polyline(self, prev: dict[int, int], discs: FloatArray) -> FloatArray:
        """The path from the start to the goal along the edges ``prev`` reached them by."""
        xy_arr = np.array(self.xy)
        chain: list[tuple[int, int]] = []  # (node, edge that reached it)
        node = 1
        while node != 0:
            e = prev[node]
            chain.append((node, e))
            eu, ev, _, _ = self.edges[e]
            node = eu if ev == node else ev
        chain.reverse()
        pts_out: list[FloatArray] = [xy_arr[0][None]]
        for node, e in chain:
            eu, _, _, arc = self.edges[e]
            if arc is not None:
                k, a0, span = arc
                pts = _arc_points(discs[k, :2], float(discs[k, 2]), a0, span)
                if node == eu:  # travelled from v back to u: clockwise
                    pts = pts[::-1]
                pts_out.append(pts[1:])
            else:
                pts_out.append(xy_arr[node][None])
        return np.vstack(pts_out)


def _arc_points(c: FloatArray, r: float, a0: float, span: float) -> FloatArray:
    """Points every <= 1 cm along the arc of circle (c, r) from angle a0, ccw by span."""
    count = max(2, math.ceil(r * span / _ARC_STEP) + 1)
    th = a0 + np.linspace(0.0, span, count)
    return np.column_stack([c[0] + r * np.cos(th), c[1] + r * np.sin(th)])


def _dijkstra(adj: list[list[tuple[int, float, int]]], source: int
              ) -> tuple[dict[int, float], dict[int, int]]:
    """Distances from ``source`` and, per reached node, the edge it was reached by."""
    dist = {source: 0.0}
    prev: dict[int, int] = {}
    heap = [(0.0, source)]
    done: set[int] = set()
    while heap:
        du, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for v, w, e in adj[u]:
            nd = du + w
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                prev[v] = e
                heapq.heappush(heap, (nd, v))
    return dist, prev


def path_length(xy: ArrayLike) -> float:
    """Length of a polyline (N, 2): the sum of its step lengths (p_a of §VI-B)."""
    pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return 0.0
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())


__all__ = [
    "DEFAULT_MARGIN",
    "Obstacles",
    "PlanningError",
    "ShortestPath",
    "path_length",
    "point_segment_distance",
    "points_in_polygon",
    "segment_segment_distance",
    "shortest_path",
]
