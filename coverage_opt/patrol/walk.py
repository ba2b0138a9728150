"""The walk: start centre and the paper's greedy spiral, completed with jumps.

:func:`start_centre` picks the start centre, its reference heading and the turning sense;
:func:`spiral_walk` runs the greedy spiral over the neighbour graph, breaking ties by the
direction to the nearest boundary (:class:`_BoundaryDirection`), and in ``complete`` mode
leaves dead ends by the jump paths of :mod:`~coverage_opt.patrol.jumps` (optionally closing
with a return to the start). The result is a :class:`Walk`: route, gears, leg kinds and first
visits, before poses are attached.

* **The paper's greedy spiral** (``mode="paper"``): from the start centre, repeatedly move to the
  unvisited neighbour with the smallest distance to the boundary of the region (Def. 2, eq. (10),
  computed exactly against the polygon boundary, holes included); stop when there is none.
  Ties (distances equal to ``1e-9`` of the scale) go first to the candidate with the fewest
  unvisited neighbours (Warnsdorff's rule: a corner centre is taken now rather than stranded),
  then to the candidate whose direction is closest to the boundary tangent that keeps the
  nearest boundary on the side where it lies now (left or right of the current heading; the
  side used last if that is undefined, initially the right), then to the lowest index.
  The tangent rule keeps one sense of circulation around the region, so the path is a spiral
  and not a zigzag. Without a start pose the walk starts at a centre of least degree in the
  neighbour graph (a corner of the pattern), nearest the boundary, lowest index: a spiral that
  starts in a corner does not run into it later, and a leaf is best visited first.
* **The complete patrol** (``mode="complete"``, the default): at a dead end with centres still
  unvisited, drive to the nearest unvisited centre along the neighbour graph, through visited
  centres only (a jump), and continue the spiral from there. Components of the neighbour graph
  that the walk cannot reach are joined by *bridges*: the shortest straight segments between
  centres of different components that lie in the region
  (:func:`~coverage_opt.patrol.graph.bridge_edges`). Optionally the path closes with a return to
  the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse

from coverage_opt.errors import InvalidParameterError
from coverage_opt.patrol.common import (
    LEG_JUMP,
    LEG_RETURN,
    LEG_STEP,
    MAX_TURN,
    PatrolMode,
    check_centres,
    frozen,
    wrap,
)
from coverage_opt.patrol.graph import Graph
from coverage_opt.patrol.jumps import jump, return_to_start
from coverage_opt.types import FloatArray, IntArray, Pose

__all__ = ["Walk", "start_centre", "spiral_walk"]


def _boundary_heading(polygon: Any, point: FloatArray) -> tuple[float, float]:
    """Heading [rad] along the nearest boundary with the boundary on the right, and the
    direction [rad] from ``point`` to its nearest boundary point (``nan`` if on the boundary)."""
    import shapely

    p = shapely.Point(point)
    line = shapely.shortest_line(p, polygon.boundary)
    (x0, y0), (x1, y1) = np.asarray(line.coords)
    if math.hypot(x1 - x0, y1 - y0) > 0.0:
        to_b = math.atan2(y1 - y0, x1 - x0)
        return wrap(to_b + math.pi / 2.0), to_b
    # On the boundary: follow the local tangent, oriented so the interior is on the left.
    boundary = polygon.boundary
    s = boundary.project(p)
    h = 1e-6 * max(1.0, math.sqrt(polygon.area))
    a = np.asarray(boundary.interpolate(max(s - h, 0.0)).coords[0])
    b = np.asarray(boundary.interpolate(s + h).coords[0])
    t = math.atan2(b[1] - a[1], b[0] - a[0])
    left = np.asarray(point) + 1e-3 * h * np.array([-math.sin(t), math.cos(t)])
    if not polygon.covers(shapely.Point(left)):
        t = wrap(t + math.pi)
    return t, math.nan


def start_centre(
    centers: ArrayLike,
    boundary_distance: ArrayLike,
    polygon: Any,
    start: Pose | None = None,
    degree: ArrayLike | None = None,
) -> tuple[int, float, int]:
    """Start centre, reference heading and preferred turning sense of the spiral.

    With a start pose: the centre nearest to it (lowest index on ties), its heading, and the
    side (left or right of that heading) on which the nearest boundary lies. Without: a centre of
    least ``degree`` (when given), nearest the boundary, lowest index; heading along the nearest
    boundary with the boundary on the right (counter-clockwise around the exterior).

    Parameters
    ----------
    centers : array_like, shape (N, 2)
        Centres [m].
    boundary_distance : array_like, shape (N,)
        Their distances to the boundary [m].
    polygon : shapely.Polygon
        The region.
    start : Pose or None
        The robot's start pose.
    degree : array_like of int, shape (N,), optional
        Number of neighbours of each centre.

    Returns
    -------
    index : int
        Start centre.
    heading : float
        Reference heading [rad] for the tie-break of the first step.
    sense : int
        ``-1``: the boundary is taken to be on the right; ``+1``: on the left.
    """
    pts = check_centres(centers)
    d = np.asarray(boundary_distance, dtype=float)
    if start is None:
        if degree is None:
            i = int(np.argmin(d))
        else:
            i = int(np.lexsort((np.arange(d.size), d, np.asarray(degree)))[0])
        heading, _ = _boundary_heading(polygon, pts[i])
        return i, heading, -1
    i = int(np.argmin(np.hypot(pts[:, 0] - start.x, pts[:, 1] - start.y)))
    heading = wrap(float(start.theta))
    _, to_b = _boundary_heading(polygon, pts[i])
    sense = -1
    if math.isfinite(to_b) and math.sin(to_b - heading) > 0.0:
        sense = 1  # the boundary lies on the left of the start heading
    return i, heading, sense


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class Walk:
    """The driven sequence of a patrol, before poses are attached.

    Attributes
    ----------
    route : numpy.ndarray of int, shape (M,)
        Every waypoint's centre index, in driving order, re-visits included.
    gears : numpy.ndarray of int8, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse, per leg.
    kinds : numpy.ndarray of int8, shape (M - 1,)
        :data:`LEG_STEP`, :data:`LEG_JUMP` or :data:`LEG_RETURN` per leg.
    order : numpy.ndarray of int, shape (K,)
        Centres in the order of their first visit (``K <= N``).
    jumps : int
        Number of jump paths (dead ends left with a jump).
    """

    route: IntArray
    gears: np.ndarray
    kinds: np.ndarray
    order: IntArray
    jumps: int


def spiral_walk(
    neighbours: sparse.csr_array,
    centers: ArrayLike,
    boundary_distance: ArrayLike,
    start: int,
    heading: float,
    *,
    sense: int = -1,
    mode: PatrolMode = "complete",
    closed: bool = False,
    bridges: sparse.csr_array | None = None,
    polygon: Any = None,
) -> Walk:
    """The greedy spiral of Sec. III-B, optionally completed with jumps and closed.

    Each step goes to the unvisited neighbour with the smallest distance to the boundary,
    among those reachable without turning back (a turn above :data:`MAX_TURN`). Ties (equal
    distances to ``1e-9`` of the scale) go to the candidate with the fewest unvisited
    neighbours, then to the one whose direction is closest to the tangent of the nearest
    boundary that keeps that boundary on the side where it lies relative to the current heading
    (if the current centre is on the boundary or the boundary is straight ahead: the side used
    last, initially ``sense``), then to the lowest index. In ``complete`` mode a dead end is left
    by the shortest path through visited centres to the nearest unvisited one, arriving forward
    (see :func:`~coverage_opt.patrol.jumps.jump`; in reverse only when no forward arrival
    exists, out of a straight corridor behind a leaf); the spiral continues from there.

    Parameters
    ----------
    neighbours : scipy.sparse.csr_array, shape (N, N)
        Neighbour graph (Def. 1) with edge lengths [m]: the candidates of each greedy step.
    centers : array_like, shape (N, 2)
        Centres [m].
    boundary_distance : array_like, shape (N,)
        Distance of each centre to the boundary of the region (Def. 2) [m].
    start : int
        Start centre.
    heading : float
        Reference heading [rad] for the tie-break of the first step.
    sense : {-1, 1}, optional
        Side of the boundary assumed on ties until one is known: ``-1`` right, ``+1`` left.
    mode : {"paper", "complete"}, optional
        ``"paper"`` stops at the first dead end; ``"complete"`` jumps on.
    closed : bool, optional
        Return to the start at the end (for repeated patrols).
    bridges : scipy.sparse.csr_array, optional
        Extra edges usable by jumps and the return only (see
        :func:`~coverage_opt.patrol.graph.bridge_edges`).
    polygon : shapely.Polygon, optional
        The region, used to find the nearest boundary on ties; without it ties use the
        Warnsdorff count, then the turn closest to straight on.

    Returns
    -------
    Walk
        The route, gears, leg kinds, first-visit order and number of jumps.
    """
    pts = check_centres(centers)
    n = pts.shape[0]
    if mode not in ("paper", "complete"):
        raise InvalidParameterError(f"mode must be 'paper' or 'complete', got {mode!r}")
    if sense not in (-1, 1):
        raise InvalidParameterError(f"sense must be -1 or 1, got {sense!r}")
    if not (0 <= int(start) < n):
        raise InvalidParameterError(f"start must be a centre index in [0, {n}), got {start!r}")
    start = int(start)
    bd_arr = np.asarray(boundary_distance, dtype=float)
    if bd_arr.shape != (n,):
        raise InvalidParameterError(
            f"boundary_distance must have shape ({n},), got {bd_arr.shape}"
        )
    steps = Graph(neighbours, pts)
    if bridges is None or bridges.nnz == 0:
        jump_graph = steps
    else:
        jump_graph = Graph(sparse.csr_array(neighbours + bridges), pts)
    boundary = _BoundaryDirection(polygon, pts) if polygon is not None else None

    # The loop below is the cost of the stage (one pass per centre): it reads the graph through
    # memoryviews (no Python lists of 10^6 objects), keeps the visited flags in one bytearray
    # that numpy sees as the boolean array `visited` (no per-step numpy write), and records
    # gears and kinds only for jump and return legs (greedy steps are forward LEG_STEPs).
    s_ptr, s_idx, s_ang = steps.ptr_l, steps.idx_l, steps.ang_l
    bd_arr = np.ascontiguousarray(bd_arr)
    bd = memoryview(bd_arr)  # type: ignore[arg-type]  # numpy stubs: no __buffer__ on 3.11
    scale = float(np.median(steps.length)) if steps.length.size else 1.0
    tol = 1e-9 * max(scale, float(np.max(np.abs(pts))))
    two_pi, pi = 2.0 * math.pi, math.pi
    inf, max_turn, min_turn = math.inf, MAX_TURN, -MAX_TURN  # locals: faster in the loop

    seen = bytearray(n)
    visited = np.frombuffer(seen, dtype=np.bool_)  # the same memory as `seen`
    seen[start] = 1
    route = [start]
    special: list[tuple[int, int, list[int]]] = []  # (first leg, kind, gears) of jumps/returns
    order = [start]
    jumps = 0
    u = start
    phi = wrap(float(heading))
    constrained = False  # the first step is free: the first pose takes the outgoing heading

    while True:
        # ---- greedy step: unvisited neighbour nearest the boundary ----
        best_w = -1
        best_d = inf
        best_t = 0.0
        tie = False
        for e in range(s_ptr[u], s_ptr[u + 1]):
            w = s_idx[e]
            if seen[w]:
                continue
            t = (s_ang[e] - phi + pi) % two_pi - pi
            if constrained and (t > max_turn or t < min_turn):
                continue
            d = bd[w]
            if d < best_d - tol:
                best_w, best_d, best_t, tie = w, d, t, False
            elif d <= best_d + tol:
                tie = True
                if best_d > d:
                    best_d = d
        if best_w >= 0 and tie:
            to_b = math.nan
            if boundary is not None:
                to_b = boundary.of_centre(u)
                if to_b == to_b:
                    cross = math.sin(to_b - phi)
                    if abs(cross) > 1e-9:
                        sense = 1 if cross > 0 else -1
            tangent = wrap(to_b - sense * pi / 2) if to_b == to_b else phi
            best_key = None
            for e in range(s_ptr[u], s_ptr[u + 1]):
                w = s_idx[e]
                if seen[w] or bd[w] > best_d + tol:
                    continue
                t = (s_ang[e] - phi + pi) % two_pi - pi
                if constrained and (t > max_turn or t < min_turn):
                    continue
                free = 0  # Warnsdorff: prefer the candidate with the fewest onward options
                for f in range(s_ptr[w], s_ptr[w + 1]):
                    free += not seen[s_idx[f]]
                key = (free, abs(wrap(s_ang[e] - tangent)), w)
                if best_key is None or key < best_key:
                    best_key, best_w, best_t = key, w, t
        if best_w >= 0:
            route.append(best_w)
            order.append(best_w)
            seen[best_w] = 1
            u, phi, constrained = best_w, (phi + best_t + pi) % two_pi - pi, True
            continue
        if mode == "paper" or len(order) == n:
            break
        # ---- jump: nearest unvisited centre through visited ones ----
        legs = jump(jump_graph, pts, u, phi if constrained else None, visited, bd_arr)
        if legs is None:
            break  # the rest cannot be reached: reported as unvisited
        jumps += 1
        special.append((len(route) - 1, LEG_JUMP, [g for _, g in legs]))
        prev = u
        for w, _g in legs:
            route.append(w)
            prev, u = u, w
        d = pts[u] - pts[prev]
        phi = math.atan2(d[1], d[0])  # heading direction on arrival (facing back if reversed)
        if legs[-1][1] == -1:
            phi = wrap(phi + math.pi)
        constrained = True
        order.append(u)
        seen[u] = 1

    if closed and len(route) > 1:
        d0 = pts[route[1]] - pts[route[0]]
        phi_first = math.atan2(d0[1], d0[0])
        first_gear = special[0][2][0] if special and special[0][0] == 0 else 1
        if first_gear == -1:  # pragma: no cover - the first leg is a greedy step or a jump leg
            phi_first = wrap(phi_first + math.pi)
        legs = return_to_start(jump_graph, pts, u, phi, start, phi_first, bd_arr, visited)
        if legs is None:  # pragma: no cover - the walk's own legs always lead back
            raise RuntimeError("no way back to the start along the visited centres")
        special.append((len(route) - 1, LEG_RETURN, [g for _, g in legs]))
        route.extend(w for w, _ in legs)

    gears = np.ones(len(route) - 1, dtype=np.int8)
    kinds = np.full(len(route) - 1, LEG_STEP, dtype=np.int8)
    for first, kind, leg_gears in special:
        gears[first : first + len(leg_gears)] = leg_gears
        kinds[first : first + len(leg_gears)] = kind
    return Walk(
        route=frozen(np.asarray(route, dtype=np.int64)),
        gears=frozen(gears),
        kinds=frozen(kinds),
        order=frozen(np.asarray(order, dtype=np.int64)),
        jumps=jumps,
    )


def _segments(polygon: Any) -> FloatArray:
    """Boundary segments ``(S, 4)`` = ``x0, y0, x1, y1`` of a polygon, holes included [m]."""
    rings = [polygon.exterior, *polygon.interiors]
    parts = []
    for ring in rings:
        c = np.asarray(ring.coords, dtype=float)
        parts.append(np.hstack([c[:-1], c[1:]]))
    return np.vstack(parts)


class _BoundaryDirection:
    """Direction [rad] from a centre to its nearest point on the boundary of a polygon.

    Only the greedy walk's ties need it (about 2 % of the steps on the 10^6 benchmark), at
    runs of centres with consecutive indices (a lattice column along a boundary edge). So the
    per-centre part is computed for a block of :attr:`BLOCK` consecutive centres at the first
    tie in the block, with numpy over (block, segments) arrays, and cached; every operation is
    applied element by element as in the per-point formula (projection parameter clipped to
    the segment, foot point, distance, first nearest segment), so the direction is the same as
    computed point by point (``tests/patrol/test_patrol.py`` checks this bit for bit).
    """

    BLOCK = 256

    def __init__(self, polygon: Any, pts: FloatArray) -> None:
        segments = _segments(polygon)
        self.a = segments[:, :2]
        self.ab = segments[:, 2:] - self.a
        den = np.einsum("ij,ij->i", self.ab, self.ab)
        self.den = np.where(den > 0, den, 1.0)
        self.pts = pts
        self.cache: dict[int, tuple[FloatArray, FloatArray, np.ndarray]] = {}

    def direction(self, point: FloatArray) -> float:
        """Direction [rad] from ``point`` to its nearest boundary point (``nan`` if on it)."""
        a, ab = self.a, self.ab
        t = np.clip(np.einsum("ij,ij->i", point - a, ab) / self.den, 0.0, 1.0)
        foot = a + t[:, None] * ab
        d = np.hypot(foot[:, 0] - point[0], foot[:, 1] - point[1])
        i = int(np.argmin(d))
        if d[i] <= 0.0:
            return math.nan
        return math.atan2(foot[i, 1] - point[1], foot[i, 0] - point[0])

    def of_centre(self, index: int) -> float:
        """:meth:`direction` of centre ``index`` of ``pts``, computed by blocks."""
        block, k = divmod(index, self.BLOCK)
        got = self.cache.get(block)
        if got is None:
            got = self._block(self.pts[block * self.BLOCK : (block + 1) * self.BLOCK])
            self.cache[block] = got
        dy, dx, on = got
        if on[k]:
            return math.nan
        return math.atan2(dy[k], dx[k])

    def _block(self, p: FloatArray) -> tuple[FloatArray, FloatArray, np.ndarray]:
        a, ab = self.a, self.ab
        t = np.clip(np.einsum("bij,ij->bi", p[:, None, :] - a, ab) / self.den, 0.0, 1.0)
        fx = a[:, 0] + t * ab[:, 0]
        fy = a[:, 1] + t * ab[:, 1]
        d = np.hypot(fx - p[:, :1], fy - p[:, 1:])
        i = np.argmin(d, axis=1)
        r = np.arange(len(p))
        return fy[r, i] - p[:, 1], fx[r, i] - p[:, 0], d[r, i] <= 0.0
