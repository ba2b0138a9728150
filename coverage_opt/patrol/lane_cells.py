"""Convex cells of a region for the lane patrol, their order and the transfers between them.

* :func:`convex_cells`: a convex polygon without holes is its own cell. Otherwise a
  trapezoidal decomposition along a sweep direction (default the long side of the minimum-area
  rectangle of the region's hull; :func:`sweep_angles` lists the candidates the lane patrol
  chooses from: that one and every edge direction): every vertex (exterior and holes) cuts
  the region with a line across the sweep, each connected piece of a slab between two
  consecutive cuts is a trapezoid (no vertex inside it, so it is convex), and vertically
  adjacent pieces are merged greedily, largest first, while the union stays convex (its hull
  adds at most 1e-9 of its area). Along some directions two vertices' ordinates differ by
  rounding only; the piece between them can then join two trapezoids by a sliver and is not
  convex (the pond along its edges (8, -1)): the lane patrol skips such a sweep. This is a
  boustrophedon decomposition restricted to convex cells, which is what the ring-and-lanes
  plan of a cell (:mod:`coverage_opt.patrol.lanes`) needs.
* :func:`order_cells`: greedy nearest neighbour from the cell nearest the start (no start:
  from each way to drive each cell, the shortest hops kept), each cell entered at its first
  waypoint, or driven backwards (poses reversed, headings flipped) when
  its last waypoint is nearer; with ``rings``, a ring-only cell (a closed ring) is entered and
  left at its waypoint nearest to where the robot is, either way round.
* :func:`transfer_path`: the shortest path inside ``Omega`` (shrunk by a small margin) from one
  point to another: the straight segment when it lies inside, else the visibility graph of the
  shrunk region's vertices (Dijkstra).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from coverage_opt.types import FloatArray, Pose

__all__ = ["convex_cells", "sweep_angles", "cell_width", "order_cells", "transfer_path",
           "transfer_poses", "is_convex"]

_CONVEX_RTOL = 1e-9


def is_convex(poly: Any) -> bool:
    """True for a polygon without holes whose hull adds at most 1e-9 of its area."""
    if poly.geom_type != "Polygon" or len(poly.interiors) > 0:
        return False
    return bool(poly.convex_hull.area - poly.area <= _CONVEX_RTOL * poly.area)


def _sweep_angle(poly: Any) -> float:
    rect = shapely.minimum_rotated_rectangle(poly)
    v = np.asarray(rect.exterior.coords)
    e = np.diff(v[:3], axis=0)
    k = int(np.argmax(np.hypot(e[:, 0], e[:, 1])))
    return math.atan2(e[k, 1], e[k, 0])


def sweep_angles(poly: Any) -> list[float]:
    """Candidate sweep directions [rad] of :func:`convex_cells` for a polygon: the
    minimum-area rectangle's long side first (the default), then the direction of every edge
    (exterior and holes, in their order, in ``[0, pi)``), each direction once (modulo ``pi``,
    within 1e-9 rad).

    A cut along an edge's own direction passes through both its ends, so the edge bounds
    cells instead of cutting a sliver off them: the field with the pond (a parallelogram
    hole whose long edges are 7.1 degrees off the x axis) is 6 cells along x, two of them 1 m
    high, and 4 cells at least 6 m wide along either pair of the pond's edges."""
    first = _sweep_angle(poly)
    out = [first]
    rings = [poly.exterior, *poly.interiors]
    for r in rings:
        d = np.diff(np.asarray(r.coords), axis=0)
        for a in (np.arctan2(d[:, 1], d[:, 0]) % math.pi).tolist():
            if all(abs(math.remainder(a - b, math.pi)) > 1e-9 for b in out):
                out.append(float(a))
    return out


def cell_width(cell: Any) -> float:
    """Width of a convex cell [m]: the short side of its minimum-area rectangle."""
    v = np.asarray(shapely.minimum_rotated_rectangle(cell).exterior.coords)
    e = np.hypot(*np.diff(v[:3], axis=0).T)
    return float(np.min(e))


def convex_cells(poly: Any, angle: float | None = None) -> list[Any]:
    """Convex cells covering ``poly`` exactly (disjoint interiors), see the module docstring;
    ``angle`` [rad]: the sweep direction (default the minimum-area rectangle's long side)."""
    if poly.geom_type == "MultiPolygon":
        return [c for g in poly.geoms for c in convex_cells(g, angle)]
    if is_convex(poly):
        return [poly]
    from shapely import affinity

    a = _sweep_angle(poly) if angle is None else float(angle)
    frame = affinity.rotate(poly, -a, origin=(0.0, 0.0), use_radians=True)
    coords = [np.asarray(frame.exterior.coords)] + [np.asarray(r.coords) for r in frame.interiors]
    # the vertices' own ordinates (rounded ones cut slivers 1e-14 m high off the slabs, which
    # the merge below then joined to a cell: the L-shape's inner arm came out 20.7 m wide)
    ys = np.unique(np.concatenate([c[:, 1] for c in coords]))
    ys = ys[np.concatenate([[True], np.diff(ys) > 1e-9 * math.sqrt(frame.area)])]
    x0, _, x1, _ = frame.bounds
    pieces: list[tuple[int, Any]] = []
    for i in range(ys.size - 1):
        slab = shapely.box(x0 - 1.0, ys[i], x1 + 1.0, ys[i + 1]).intersection(frame)
        for g in getattr(slab, "geoms", [slab]):
            if g.geom_type == "Polygon" and g.area > 1e-12 * frame.area:
                pieces.append((i, g))
    cells = [g for _, g in pieces]
    merged = True
    while merged:
        merged = False
        order = sorted(range(len(cells)), key=lambda k: -cells[k].area)
        for i in order:
            for j in order:
                if i == j or cells[i] is None or cells[j] is None:
                    continue
                shared = cells[i].intersection(cells[j])
                if shared.length <= 1e-9 * math.sqrt(frame.area):
                    continue
                u = shapely.union(cells[i], cells[j])
                if u.geom_type == "Polygon" and is_convex(u):
                    cells[i] = u.simplify(0.0)
                    cells[j] = None
                    merged = True
        cells = [c for c in cells if c is not None]
    return [affinity.rotate(c, a, origin=(0.0, 0.0), use_radians=True) for c in cells]


def _reversed(plan: Any) -> Any:
    from dataclasses import replace

    from coverage_opt.patrol.common import frozen, wrap_arr

    p = np.asarray(plan.poses)[::-1].copy()
    p[:, 2] = wrap_arr(p[:, 2] + math.pi)
    return replace(plan, poses=frozen(p), kinds=frozen(np.asarray(plan.kinds)[::-1].copy()))


def _entries(plan: Any, rings: bool) -> list[Any]:
    """The ways to drive a cell's plan: as planned, backwards, and with ``rings`` a closed
    ring-only plan (pattern ``"ring"``, last pose = first) from each of its waypoints, both
    ways."""
    out = [plan, _reversed(plan)]
    ps = np.asarray(plan.poses)
    if not (rings and plan.pattern == "ring" and ps.shape[0] > 3
            and float(np.hypot(*(ps[0, :2] - ps[-1, :2]))) < 1e-9):
        return out
    from dataclasses import replace

    from coverage_opt.patrol.common import frozen

    kinds = np.asarray(plan.kinds)
    m = ps.shape[0] - 1
    for k in range(1, m):
        turned = replace(plan, poses=frozen(np.vstack([ps[k:m], ps[: k + 1]])),
                         kinds=frozen(np.concatenate([kinds[k:], kinds[:k]])))
        out += [turned, _reversed(turned)]
    return out


def order_cells(plans: list[Any], region: Any, start: Pose | None, *,
                rings: bool = False) -> list[Any]:
    """Greedy order of the cells' plans (see the module docstring); transfers are not added
    here (:func:`transfer_path`). ``rings``: a closed ring-only cell is entered at its
    waypoint nearest to where the robot is (and left there), not only at its ends. Without a
    ``start`` every way to drive every cell is tried as the first, the greedy order from its
    end, and the order with the shortest straight hops between the cells is kept."""
    if len(plans) <= 1:
        return list(plans)
    ways = [_entries(p, rings) for p in plans]
    if start is not None:
        return _greedy(ways, list(range(len(plans))), np.array([start.x, start.y]))
    best: tuple[float, list[Any]] | None = None
    for k, first in enumerate(ways):
        rest = [i for i in range(len(plans)) if i != k]
        for way in first:
            order = [way, *_greedy(ways, rest, np.asarray(way.poses)[-1, :2])]
            hops = sum(
                float(np.hypot(*(np.asarray(b.poses)[0, :2] - np.asarray(a.poses)[-1, :2])))
                for a, b in zip(order[:-1], order[1:], strict=True)
            )
            if best is None or hops < best[0] - 1e-9:
                best = (hops, order)
    assert best is not None
    return best[1]


def _greedy(ways: list[list[Any]], left: list[int], here: FloatArray) -> list[Any]:
    """Nearest next cell entry from ``here`` until every cell of ``left`` is driven."""
    left = list(left)
    out = []
    while left:
        best: tuple[float, int, Any] = (math.inf, 0, None)
        for k in left:
            for way in ways[k]:
                d = float(np.hypot(*(np.asarray(way.poses)[0, :2] - here)))
                if d < best[0] - 1e-12:
                    best = (d, k, way)
        _, k, way = best
        left.remove(k)
        out.append(way)
        here = np.asarray(way.poses)[-1, :2]
    return out


def transfer_path(region: Any, a: FloatArray, b: FloatArray, margin: float) -> FloatArray:
    """Points ``(k, 2)`` from ``a`` to ``b`` (ends included) along the shortest path inside
    ``region`` shrunk by ``margin`` [m] (the straight segment when it lies in ``region``)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    seg = shapely.LineString([a, b])
    if region.buffer(1e-9).covers(seg):
        return np.array([a, b])
    inner = region.buffer(-margin, join_style="mitre")
    if inner.is_empty:
        inner = region
    geoms = getattr(inner, "geoms", [inner])
    verts = [np.asarray(g.exterior.coords)[:-1] for g in geoms]
    verts += [np.asarray(r.coords)[:-1] for g in geoms for r in g.interiors]
    nodes = np.vstack([a[None], b[None], *verts])
    n = nodes.shape[0]
    room = region.buffer(1e-9)
    ii, jj = np.triu_indices(n, 1)
    lines = shapely.linestrings(np.stack([nodes[ii], nodes[jj]], axis=1))
    ok = shapely.covers(room, lines)
    w = np.hypot(*(nodes[ii] - nodes[jj]).T)
    g = csr_matrix((w[ok], (ii[ok], jj[ok])), shape=(n, n))
    dist, pred = dijkstra(g, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return np.array([a, b])  # not joined inside: the straight leg (reported by the route)
    path = [1]
    while path[-1] != 0:
        path.append(int(pred[path[-1]]))
    return nodes[path[::-1]]


def transfer_poses(poly: Any, a: FloatArray, b: FloatArray, margin: float) -> FloatArray:
    """Intermediate poses ``(k, 3)`` of the shortest transfer inside ``poly`` from pose ``a``
    to pose ``b`` (:func:`transfer_path`; headings: the bisectors of the path's segments)."""
    pts = transfer_path(poly, np.asarray(a)[:2], np.asarray(b)[:2], margin)
    if pts.shape[0] <= 2:
        return np.zeros((0, 3))
    d = np.diff(pts, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    mid = h[:-1] + 0.5 * ((h[1:] - h[:-1] + np.pi) % (2 * np.pi) - np.pi)
    return np.column_stack([pts[1:-1], mid])
