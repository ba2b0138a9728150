"""Lane patrol (``mode = "lanes"``): a boundary ring and parallel lanes, turns inside ``Omega``.

Coverage is continuous along the path (eq. (1), corrected): a point is covered once the guide
point has passed within ``R_c`` of it. Lanes ``w <= 2 R_c`` apart cover a strip between them;
the difficulty is the boundary, where the lanes must turn while the guide point stays inside
``Omega``. With lanes ``2 R_c`` apart and U-turns of radius ``R_c`` kept inside, the lane ends
stop ``R_c`` short of the boundary, so the strip between two lanes that do *not* turn at that
end (every second gap) is uncovered: at its boundary midpoint the nearest path point is the
lane end, ``sqrt(R_c^2 + R_c^2)`` away. No choice of U-turn repairs it when the minimum turning
radius is about ``R_c``: a turn that reverses the heading needs ``r_min`` of depth beyond the
point where the lane ends. This module therefore covers a convex cell in two parts:

* **Ring.** A closed curve at depth ``d`` inside the cell: the boundary of ``P_in (+) disk(r_c)``
  with ``P_in`` the cell shrunk by ``d + r_c`` (straight pieces parallel to the edges at depth
  ``d``, arcs of radius ``r_c`` >= the turn radius at the corners). It covers every point of the
  cell within depth ``d + R`` of an edge (``R`` the planning radius, below), provided every
  corner (interior angle ``alpha``) is reached: the arc passes
  ``(d + r_c) / sin(alpha / 2) - r_c`` from the corner, which must be ``<= R``; ``d`` is the
  largest value ``<= R`` that satisfies this at every corner.
* **Lanes** across the inner part ``I`` (the cell shrunk by ``D = d + R``): ``n =
  ceil(H / 2R)`` lanes for the height ``H`` of ``I`` across the lane direction, ``w = H / n``
  apart, lane ``k`` spanning the ``x``-extent of ``I`` within its slab ``|y - y_k| <= w / 2``.
  Every point of ``I`` is then within ``w / 2 <= R`` of a lane, every other point of the cell
  within ``R`` of the ring.
* **Turns** happen in the band between ``I`` and the boundary (depth ``D``). Adjacent lanes are
  joined by a half-turn of radius ``w / 2`` when ``w / 2 >= r_t`` (boustrophedon, the ring is
  driven first); otherwise lanes are driven in two passes, ``0, 2, 4, ...`` then the odd lanes
  back, joined by turns of radius ``r_t`` over two gaps (``2 w >= 2 r_t``), the ring lap driven
  between the passes (it also carries the robot from the last even lane to the first odd one).
  ``closed`` returns along the ring to the first lane.

``R = R_c (1 - slack)``: the planned path is the route of polynomial legs through the
waypoints (:mod:`coverage_opt.motion.route`), not the designed arcs, and the certificate works on
points of the executed path; ``slack`` is the room for both (default :data:`LANE_SLACK`).
``r_t = TURN_FACTOR * r_min`` leaves room for continuous curvature.

The lane angle is chosen by search (:func:`lane_angle`): every 4 degrees in ``[0, 180)`` and
every edge direction of the cell, then every degree around the best, by the estimated length of
lanes plus turns (the ring's length does not depend on the angle). Non-convex regions and holes
are split into convex cells first (:mod:`coverage_opt.patrol.lane_cells`), which are ordered
greedily by the transfer from the end of one to the start of the next.

The waypoints carry the designed headings (tangents of the designed curve); the route's states
(heading and steering at every waypoint, continuous curvature, steering and steering-rate
limits, guide point inside ``Omega``) are chosen by the drivable-patrol motion layer
(:func:`coverage_opt.motion.route.route_states`), which also inserts via poses where a designed
turn is not drivable. Whether the result covers ``Omega`` is not assumed: the simulation and
:func:`coverage_opt.cover.path_certificate.path_coverage` certify it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely import affinity

from coverage_opt.errors import InvalidParameterError
from coverage_opt.patrol.common import frozen, wrap
from coverage_opt.types import FloatArray, IntArray, Pose
from coverage_opt.validate import nonnegative, positive

__all__ = [
    "LANE_SLACK",
    "ARC_STEP",
    "TURN_CLEARANCE",
    "CORNER_MARGIN",
    "TURN_FACTOR",
    "LEG_LANE",
    "LEG_TURN",
    "LEG_RING",
    "LEG_TRANSFER",
    "LanePatrol",
    "CellPlan",
    "plan_lanes",
    "lane_angle",
    "ring_depth",
]

LANE_SLACK = 0.02
"""Planning radius ``R = R_c (1 - LANE_SLACK)``: room for the polynomial legs' deviation from
the designed turns and for the spacing of the certificate's path samples."""

TURN_FACTOR = 1.25
"""Designed turn radius in minimum turning radii: the route search keeps 10 % of the steering
limit in reserve (:class:`~coverage_opt.motion.route_eval.RouteContext`), and the polynomial
legs need a little more curvature than the arc they follow."""

CORNER_MARGIN = 0.02
"""The ring passes the corners this fraction of ``R`` closer than ``R`` (on top of the slack):
the corners are the only places where the design has no other spare distance, and the
polynomial legs across a corner arc do not follow it exactly."""

TURN_CLEARANCE = 0.04
"""Designed turn waypoints stay this many ``r_t`` inside the cell (lanes are shortened at that
end otherwise); 0.04 keeps the 100 m x 60 m field's turns (apex 0.045 ``r_t`` inside) as
designed."""

ARC_STEP = math.pi / 6
"""Largest heading change [rad] between two waypoints on a designed arc."""

LEG_LANE = 0
"""Leg kind: along a lane."""
LEG_TURN = 1
"""Leg kind: a turn between two lanes."""
LEG_RING = 2
"""Leg kind: on the boundary ring, or joining it."""
LEG_TRANSFER = 3
"""Leg kind: from one cell to the next."""

_ANGLE_STEP = math.radians(1.0)
_COARSE_STEP = math.radians(4.0)
_MIN_LEG = 1e-6


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class CellPlan:
    """The lanes of one convex cell (world frame).

    Attributes
    ----------
    polygon : shapely.Polygon
        The cell.
    angle : float
        Lane direction [rad].
    lanes : int
        Number of lanes.
    spacing : float
        Distance between neighbouring lanes [m] (0 without lanes).
    ring_depth : float
        Depth ``d`` of the ring inside the cell [m].
    pattern : str
        ``"boustrophedon"``, ``"skip"`` (two passes) or ``"ring"`` (no lanes).
    turns : int
        Turns between lanes.
    poses : numpy.ndarray, shape (m, 3)
        The cell's waypoints in driving order.
    kinds : numpy.ndarray of int, shape (m - 1,)
    """

    polygon: Any
    angle: float
    lanes: int
    spacing: float
    ring_depth: float
    pattern: str
    turns: int
    poses: FloatArray
    kinds: IntArray


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class LanePatrol:
    """A lane patrol of a region (:func:`plan_lanes`); the simulation drives it like a
    :class:`~coverage_opt.patrol.path.PatrolPath` (``poses``, ``gears``, ``length``).

    Attributes
    ----------
    mode : str
        ``"lanes"``.
    poses : numpy.ndarray, shape (M, 3)
        Waypoints ``(x, y, theta)`` with the designed headings [m, m, rad].
    gears : numpy.ndarray of int8, shape (M - 1,)
        All ``+1`` (lanes are driven forward).
    kinds : numpy.ndarray of int8, shape (M - 1,)
        :data:`LEG_LANE`, :data:`LEG_TURN`, :data:`LEG_RING`, :data:`LEG_TRANSFER`.
    route, order : numpy.ndarray of int, shape (M,)
        ``0 .. M-1`` (every waypoint is its own target).
    cells : tuple of CellPlan
    closed : bool
    radius : float
        ``R_c`` [m].
    plan_radius : float
        ``R = R_c (1 - slack)`` [m].
    turn_radius : float
        Designed turn radius ``r_t`` [m].
    length : float
        Length of the designed path (lanes, arcs, straight transfers) [m].
    seconds : float
        Planning wall time [s].
    fixed_states : numpy.ndarray, shape (M, 2)
        ``(theta, phi)`` the route's states must keep (NaN: free): the designed heading and
        zero steering at both ends of every straight piece between two straight lead legs
        (lanes and the ring's long sides), so that they are driven straight (passed to
        :func:`coverage_opt.motion.route.route_states` by the simulation).
    """

    mode: str
    poses: FloatArray
    gears: np.ndarray
    kinds: np.ndarray
    route: IntArray
    order: IntArray
    cells: tuple[CellPlan, ...]
    closed: bool
    radius: float
    plan_radius: float
    turn_radius: float
    length: float
    seconds: float
    fixed_states: FloatArray

    @property
    def visited_fraction(self) -> float:
        """Always 1 (every waypoint is on the route)."""
        return 1.0

    @property
    def lanes(self) -> int:
        return sum(c.lanes for c in self.cells)

    @property
    def turns(self) -> int:
        """Turns between lanes plus ring joins (every change of direction of about pi/2 or
        more at a lane end)."""
        return sum(c.turns for c in self.cells)

    @property
    def waypoints(self) -> tuple[Pose, ...]:
        return tuple(Pose(float(x), float(y), float(t)) for x, y, t in self.poses)

    def metrics(self) -> dict[str, Any]:
        """Plain numbers: ``mode``, ``cells``, ``lanes``, ``turns``, ``waypoints``,
        ``length`` [m], ``lane_length`` [m], ``angles`` [deg], ``spacing`` [m] (per cell),
        ``ring_depth`` [m] (per cell), ``patterns``, ``plan_radius``, ``turn_radius`` [m],
        ``closed``, ``seconds``."""
        seg = np.hypot(*np.diff(self.poses[:, :2], axis=0).T)
        return {
            "mode": self.mode,
            "cells": len(self.cells),
            "lanes": self.lanes,
            "turns": self.turns,
            "waypoints": int(self.poses.shape[0]),
            "length": self.length,
            "lane_length": float(seg[np.asarray(self.kinds) == LEG_LANE].sum()),
            "angles": [math.degrees(c.angle) for c in self.cells],
            "spacing": [c.spacing for c in self.cells],
            "ring_depth": [c.ring_depth for c in self.cells],
            "patterns": [c.pattern for c in self.cells],
            "plan_radius": self.plan_radius,
            "turn_radius": self.turn_radius,
            "closed": self.closed,
            "seconds": self.seconds,
        }


# ====================================================================== geometry helpers
def _rot(theta: float) -> FloatArray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _to_frame(geom: Any, angle: float) -> Any:
    """``geom`` in the lane frame (lanes along x): rotated by ``-angle`` about the origin."""
    return affinity.rotate(geom, -angle, origin=(0.0, 0.0), use_radians=True)


def _poses_to_world(poses: FloatArray, angle: float) -> FloatArray:
    out = np.asarray(poses, dtype=float).copy()
    if out.size == 0:
        return out.reshape(0, 3)
    out[:, :2] = out[:, :2] @ _rot(angle).T
    out[:, 2] = [wrap(t + angle) for t in out[:, 2]]
    return out


def _corner_angles(poly: Any) -> FloatArray:
    """Interior angles [rad] of a convex polygon's vertices (collinear ones dropped)."""
    v = np.asarray(shapely.orient_polygons(poly).exterior.coords)[:-1]
    e_in = v - np.roll(v, 1, axis=0)
    e_out = np.roll(v, -1, axis=0) - v
    turn = np.arctan2(
        e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0], np.einsum("ij,ij->i", e_in, e_out)
    )
    turn = turn[np.abs(turn) > 1e-9]
    return np.pi - np.abs(turn)


def ring_depth(poly: Any, plan_radius: float, corner_radius: float) -> float:
    """Largest ring depth ``d <= R`` whose corner arcs (radius ``r_c``) pass within ``R`` of
    every corner of the convex cell: ``d = min(R, min_v (R + r_c) sin(alpha_v / 2) - r_c)``.

    Negative when some corner is too sharp for an arc of radius ``r_c`` to come within ``R``
    of it (the ring is then placed at depth 0 and that corner is left to the certificate).

    Examples
    --------
    >>> import shapely
    >>> round(ring_depth(shapely.box(0, 0, 100, 60), 2.45, 2.625), 4)
    0.9636
    """
    ang = _corner_angles(poly)
    if ang.size == 0:
        return float(plan_radius)
    d = (plan_radius + corner_radius) * np.sin(0.5 * ang) - corner_radius
    return float(min(plan_radius, float(d.min())))


def _ring_poses(cell: Any, depth: float, rc: float) -> tuple[FloatArray, Any] | None:
    """Waypoints of the ring (counter-clockwise, closed: last pose = first) and its dense
    LineString; ``None`` when the cell is too small for it."""
    inner = cell.buffer(-(depth + rc), join_style="mitre")
    if inner.is_empty or inner.geom_type != "Polygon" or inner.area <= 1e-9 * max(cell.area, 1e-12):
        return None
    inner = shapely.orient_polygons(inner.simplify(1e-9 * math.sqrt(cell.area)))
    v = np.asarray(inner.exterior.coords)[:-1]
    n = v.shape[0]
    poses: list[tuple[float, float, float]] = []
    dense: list[tuple[float, float]] = []
    for i in range(n):
        e_in = v[i] - v[i - 1]
        e_out = v[(i + 1) % n] - v[i]
        a0 = math.atan2(e_in[1], e_in[0]) - 0.5 * math.pi
        turn = wrap(math.atan2(e_out[1], e_out[0]) - math.atan2(e_in[1], e_in[0]))
        if turn < 1e-9:
            turn = 0.0
        k = max(1, math.ceil(turn / ARC_STEP - 1e-9))
        for j in range(k + 1):
            a = a0 + turn * j / k
            p = (v[i, 0] + rc * math.cos(a), v[i, 1] + rc * math.sin(a), a + 0.5 * math.pi)
            if not poses or math.hypot(p[0] - poses[-1][0], p[1] - poses[-1][1]) > _MIN_LEG:
                poses.append(p)
        m = max(2, math.ceil(turn / 0.02))
        for j in range(m + 1):
            a = a0 + turn * j / m
            dense.append((v[i, 0] + rc * math.cos(a), v[i, 1] + rc * math.sin(a)))
    poses.append(poses[0])
    dense.append(dense[0])
    return _with_leads(np.array(poses), rc), shapely.LineString(dense)


def _with_leads(poses: FloatArray, lead: float) -> FloatArray:
    """``poses`` with a waypoint ``lead`` [m] inside each end of every straight piece longer
    than ``4 lead`` (consecutive poses with the same heading): the long leg between them then
    keeps zero steering instead of trading curvature with the arcs at its ends (the search's
    bending energy barely sees a slow lateral drift over a long leg)."""
    out = [poses[0]]
    for a, b in zip(poses[:-1], poses[1:], strict=True):
        d = b[:2] - a[:2]
        n = math.hypot(*d)
        same = abs(wrap(float(b[2] - a[2]))) < 1e-9
        along = n > 0 and abs(wrap(math.atan2(d[1], d[0]) - float(a[2]))) < 1e-6
        if same and along and n > 4.0 * lead:
            u = d / n
            out.append(np.array([a[0] + lead * u[0], a[1] + lead * u[1], a[2]]))
            out.append(np.array([b[0] - lead * u[0], b[1] - lead * u[1], b[2]]))
        out.append(b)
    return np.array(out)


def _ring_pose_at(line: Any, s: float) -> tuple[float, float, float]:
    """Pose on the ring at arc length ``s`` (heading: the ring's direction there)."""
    total = line.length
    s = s % total
    p = line.interpolate(s)
    q = line.interpolate(min(s + 1e-4 * total, total)) if s + 1e-4 * total <= total else None
    if q is None:
        q = p
        p = line.interpolate(s - 1e-4 * total)
    return (p.x, p.y, math.atan2(q.y - p.y, q.x - p.x)) if q is not p else (
        q.x, q.y, math.atan2(q.y - p.y, q.x - p.x))


def _ring_path(
    ring: FloatArray, line: Any, s_from: float, s_to: float, full: bool
) -> list[tuple[float, float, float]]:
    """Ring poses from arc length ``s_from`` to ``s_to`` counter-clockwise (at least one
    lap when ``full``), ends included."""
    total = line.length
    span = (s_to - s_from) % total
    if full and span < 0.5 * total:
        span += total
    s_w = np.array([line.project(shapely.Point(x, y)) for x, y, _ in ring[:-1]])
    out = [_ring_pose_at(line, s_from)]
    for lap in (0.0, total):
        rel = (s_w - s_from) % total + lap
        for k in np.argsort(rel):
            if 1e-6 < rel[k] < span - 1e-6 and (lap == 0.0 or rel[k] >= total):
                out.append(tuple(ring[k]))
    out.append(_ring_pose_at(line, s_from + span))
    return out


def _dir(h: float) -> FloatArray:
    return np.array([math.cos(h), math.sin(h)])


# ====================================================================== lanes of a cell
def _lane_rows(inner_f: Any, radius: float) -> list[tuple[float, float, float]]:
    """Lanes ``(y, x_left, x_right)`` of the inner region in the lane frame."""
    if inner_f.is_empty or inner_f.area <= 0.0:
        return []
    _, ya, _, yb = inner_f.bounds
    h = yb - ya
    n = max(1, math.ceil(h / (2.0 * radius) - 1e-9))
    w = h / n
    ys = ya + (np.arange(n) + 0.5) * w
    boxes = shapely.box(inner_f.bounds[0] - 1.0, ys - 0.5 * w, inner_f.bounds[2] + 1.0,
                        ys + 0.5 * w)
    b = shapely.bounds(shapely.intersection(boxes, inner_f))
    rows = []
    for y, (x0, _, x1, _) in zip(ys, b, strict=True):
        if np.isfinite(x0):
            rows.append((float(y), float(x0), float(x1)))
    return rows


def _estimate(rows: list[tuple[float, float, float]], rt: float) -> float:
    """Estimated lanes + turns length [m] of a row set (the ring excluded)."""
    if not rows:
        return 0.0
    lanes = sum(x1 - x0 for _, x0, x1 in rows)
    if len(rows) < 2:
        return lanes
    w = rows[1][0] - rows[0][0]
    if 0.5 * w >= rt:
        turn = math.pi * rt + w - 2.0 * rt
        return lanes + (len(rows) - 1) * turn
    turn = math.pi * rt + max(2.0 * w - 2.0 * rt, 0.0)
    return lanes + max(len(rows) - 2, 0) * turn + 2.0 * math.pi * rt


def lane_angle(inner: Any, radius: float, turn_radius: float) -> float:
    """Lane direction [rad] in ``[0, pi)`` minimising the estimated lanes + turns length of the
    inner region: every 4 degrees and every edge direction of its hull, then every degree
    within 4 degrees of the best."""
    if inner.is_empty:
        return 0.0
    hull = inner.convex_hull
    cands = list(np.arange(0.0, math.pi, _COARSE_STEP))
    if hull.geom_type == "Polygon":
        v = np.asarray(hull.exterior.coords)
        e = np.diff(v, axis=0)
        cands += [math.atan2(y, x) % math.pi for x, y in e if math.hypot(x, y) > 0]
    best = (math.inf, 0.0)

    def visit(angles: Any) -> None:
        nonlocal best
        for a in angles:
            est = _estimate(_lane_rows(_to_frame(inner, a), radius), turn_radius)
            if est < best[0] - 1e-9:
                best = (est, float(a) % math.pi)

    visit(cands)
    a0 = best[1]
    visit(a0 + np.arange(-_COARSE_STEP, _COARSE_STEP + 1e-12, _ANGLE_STEP))
    return best[1]


def _arc(cx: float, cy: float, rho: float, out: float, sgn: float, t0: float, t1: float,
         first: bool) -> list[tuple[float, float, float]]:
    """Waypoints on the arc ``(cx, cy) + rho (out sin t, -sgn cos t)``, ``t`` from ``t0`` to
    ``t1`` in steps of at most :data:`ARC_STEP` (the start omitted unless ``first``)."""
    k = max(1, math.ceil((t1 - t0) / ARC_STEP - 1e-9))
    pts = []
    for j in range(0 if first else 1, k + 1):
        t = t0 + (t1 - t0) * j / k
        pts.append((cx + rho * out * math.sin(t), cy - rho * sgn * math.cos(t),
                    math.atan2(sgn * math.sin(t), out * math.cos(t))))
    return pts


def _turn(end: FloatArray, start: FloatArray, rt: float) -> list[tuple[float, float, float]]:
    """Waypoints of a turn from a lane end to the next lane's start (lane frame), both ends
    excluded: two quarter circles of radius ``rt`` joined by a straight piece across the lanes
    (``lat``, the distance of the lanes, is at least ``2 rt``: a half circle when equal)."""
    out = 1.0 if math.cos(end[2]) > 0 else -1.0  # outward along x
    xe = out * max(out * end[0], out * start[0])
    dy = start[1] - end[1]
    sgn = 1.0 if dy > 0 else -1.0
    lat = abs(dy)
    pts: list[tuple[float, float, float]] = []
    if abs(xe - end[0]) > _MIN_LEG:
        pts.append((xe, end[1], end[2]))
    r = min(rt, 0.5 * lat)  # the pattern keeps lat >= 2 rt
    pts += _arc(xe, end[1] + sgn * r, r, out, sgn, 0.0, 0.5 * math.pi, False)
    # second quarter: centre (xe, y2 - sgn r), same parametrisation shifted by pi/2
    pts += _arc(xe, start[1] - sgn * r, r, out, sgn, 0.5 * math.pi, math.pi,
                lat > 2.0 * r + _MIN_LEG)
    if abs(xe - start[0]) <= _MIN_LEG:
        pts = pts[:-1]  # the arc ends at the lane start itself
    return pts


def _fit_turn(
    end: FloatArray, start: FloatArray, rt: float, cell_f: Any
) -> tuple[FloatArray, FloatArray, list[tuple[float, float, float]]]:
    """The turn from ``end`` to ``start`` with both lane ends pulled back along the lanes until
    every designed turn waypoint is at least :data:`TURN_CLEARANCE` ``r_t`` inside the cell
    (at slanted lane ends the outer lane's end plus ``r_t`` can be outside)."""
    out = 1.0 if math.cos(end[2]) > 0 else -1.0
    e, s = np.array(end, dtype=float), np.array(start, dtype=float)
    clear = TURN_CLEARANCE * rt
    boundary = cell_f.boundary
    pts = _turn(e, s, rt)
    for _ in range(8):
        arr = np.array(pts).reshape(-1, 3)
        if arr.shape[0] == 0:
            break
        d = shapely.distance(boundary, shapely.points(arr[:, :2]))
        depth = np.where(shapely.contains_xy(cell_f, arr[:, 0], arr[:, 1]), d, -d)
        short = float(clear - depth.min())
        if short <= 0.0:
            break
        e[0] -= out * (short + 1e-9)
        s[0] -= out * (short + 1e-9)
        pts = _turn(e, s, rt)
    return e, s, pts


def _plan_cell(cell: Any, radius: float, rt: float, angle: float | None,
               closed: bool) -> CellPlan:
    """Ring and lanes of one convex cell (world frame)."""
    depth = min(ring_depth(cell, radius * (1.0 - CORNER_MARGIN), rt), radius)
    d = max(depth, 0.0)
    big = d + radius
    inner = cell.buffer(-big, join_style="mitre")
    a = lane_angle(inner, radius, rt) if angle is None else float(angle)
    cell_f = _to_frame(cell, a)
    inner_f = _to_frame(inner, a)
    rows = _lane_rows(inner_f, radius)
    ring = _ring_poses(cell_f, d, rt)
    poses: list[tuple[float, float, float]] = []
    kinds: list[int] = []

    def add(p: tuple[float, float, float], kind: int) -> None:
        if poses and math.hypot(p[0] - poses[-1][0], p[1] - poses[-1][1]) <= _MIN_LEG:
            return
        if poses:
            kinds.append(kind)
        poses.append((float(p[0]), float(p[1]), float(p[2])))

    w = rows[1][0] - rows[0][0] if len(rows) > 1 else 0.0
    pattern = "ring" if not rows else ("boustrophedon" if 0.5 * w >= rt or len(rows) < 2
                                      else "skip")
    if pattern == "skip":
        order = list(range(0, len(rows), 2))
        odd = list(range(1, len(rows), 2))[::-1]
    else:
        order, odd = list(range(len(rows))), []

    def lane(k: int, forward: bool) -> tuple[FloatArray, FloatArray]:
        y, x0, x1 = rows[k]
        if forward:
            return np.array([x0, y, 0.0]), np.array([x1, y, 0.0])
        return np.array([x1, y, math.pi]), np.array([x0, y, math.pi])

    def join(pose: FloatArray, into: bool) -> tuple[float, float]:
        """Ring arc length where a quarter turn to the left from/into ``pose`` meets it."""
        assert ring is not None
        line = ring[1]
        h = float(pose[2])
        step = max(radius, rt)
        if into:  # leave the ring turning left into the lane start
            target = pose[:2] - step * _dir(h) + step * _dir(h + 0.5 * math.pi)
        else:  # leave the lane end turning left onto the ring
            target = pose[:2] + step * _dir(h) + step * _dir(h + 0.5 * math.pi)
        s = line.project(shapely.Point(*target))
        return float(s), line.length

    def ring_lap(frm: FloatArray | None, to: FloatArray | None, full: bool) -> None:
        if ring is None:
            if frm is not None and to is not None:
                add(tuple(to), LEG_TRANSFER)
            return
        pts, line = ring
        s0 = join(frm, False)[0] if frm is not None else (
            join(to, True)[0] if to is not None else 0.0)
        s1 = join(to, True)[0] if to is not None else s0
        path = _ring_path(pts, line, s0, s1, full)
        for p in path:
            add(p, LEG_RING)
        if to is not None:
            add(tuple(to), LEG_RING)

    turns = 0
    forward = True
    if not rows:
        ring_lap(None, None, True)
        if ring is None:  # a tiny cell: its centroid
            c = cell_f.centroid
            add((c.x, c.y, 0.0), LEG_LANE)
    else:
        first_start, _ = lane(order[0], True)
        if pattern == "boustrophedon" and not closed:
            ring_lap(None, first_start, True)
        prev_end: FloatArray | None = None
        for passes, seq in enumerate((order, odd)):
            if not seq:
                continue
            if passes == 1:
                assert prev_end is not None
                # the odd pass starts at the side where the even pass ended
                forward = math.cos(prev_end[2]) < 0.0
                st, _ = lane(seq[0], forward)
                ring_lap(prev_end, st, True)
                turns += 2
                prev_end = None
            for k in seq:
                st, en = lane(k, forward)
                if prev_end is not None:
                    end2, st, pts = _fit_turn(prev_end, st, rt, cell_f)
                    if abs(end2[0] - prev_end[0]) > 0.0:  # the previous lane ends earlier
                        poses[-1] = (float(end2[0]), float(end2[1]), float(end2[2]))
                        if len(poses) >= 3 and (poses[-2][0] - end2[0]) * (
                            poses[-3][0] - end2[0]
                        ) <= 0.0:  # its lead-in is no longer before it
                            del poses[-2]
                            del kinds[-1]
                    for p in pts:
                        add(p, LEG_TURN)
                    add(tuple(st), LEG_TURN)
                    turns += 1
                else:
                    add(tuple(st), LEG_RING if poses else LEG_LANE)
                lead = min(rt, 0.25 * abs(en[0] - st[0]))
                if lead > _MIN_LEG:  # straight lead-out/in: the long leg keeps zero steering
                    dx = math.copysign(lead, en[0] - st[0])
                    add((st[0] + dx, st[1], st[2]), LEG_LANE)
                    add((en[0] - dx, en[1], en[2]), LEG_LANE)
                add(tuple(en), LEG_LANE)
                prev_end = en
                forward = not forward
        if closed:  # boustrophedon: the ring lap now; skip: the rest of the ring
            assert prev_end is not None
            ring_lap(prev_end, first_start, pattern == "boustrophedon")
            turns += 2
        elif pattern == "boustrophedon" and ring is not None:
            turns += 1
    arr = _poses_to_world(np.array(poses, dtype=float), a)
    return CellPlan(
        polygon=cell,
        angle=a % math.pi,
        lanes=len(rows),
        spacing=float(w),
        ring_depth=float(d),
        pattern=pattern,
        turns=turns,
        poses=frozen(arr),
        kinds=frozen(np.asarray(kinds, dtype=np.int8)),
    )


def _design_length(poses: FloatArray) -> float:
    """Length of the designed curve: per leg, the arc tangent to the start heading through
    the end point (a straight leg when the headings agree)."""
    if poses.shape[0] < 2:
        return 0.0
    d = np.diff(poses[:, :2], axis=0)
    chord = np.hypot(d[:, 0], d[:, 1])
    turn = np.abs((np.diff(poses[:, 2]) + np.pi) % (2 * np.pi) - np.pi)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(turn > 1e-9, (0.5 * turn) / np.sin(0.5 * turn), 1.0)
    return float(np.sum(chord * f))


def _transfer(poly: Any, a: FloatArray, b: FloatArray, margin: float) -> FloatArray:
    """Intermediate poses ``(k, 3)`` of the shortest transfer inside ``poly`` from pose ``a``
    to pose ``b`` (headings: the bisectors of the path's segments)."""
    from coverage_opt.patrol.lane_cells import transfer_path

    pts = transfer_path(poly, np.asarray(a)[:2], np.asarray(b)[:2], margin)
    if pts.shape[0] <= 2:
        return np.zeros((0, 3))
    d = np.diff(pts, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    mid = h[:-1] + 0.5 * ((h[1:] - h[:-1] + np.pi) % (2 * np.pi) - np.pi)
    return np.column_stack([pts[1:-1], mid])


def plan_lanes(
    region: Any,
    radius: float,
    *,
    min_turning_radius: float = 0.0,
    angle: float | None = None,
    closed: bool = False,
    slack: float = LANE_SLACK,
    start: Pose | None = None,
) -> LanePatrol:
    """Plan a lane patrol of a region (see the module docstring).

    Parameters
    ----------
    region : Region or shapely Polygon
        ``Omega`` (holes allowed; non-convex regions are split into convex cells).
    radius : float
        Coverage radius ``R_c`` [m].
    min_turning_radius : float
        The robot's ``r_min`` [m] (``Vehicle.min_turning_radius``); turns are designed with
        ``TURN_FACTOR * r_min`` (at least 1e-3 R_c).
    angle : float, optional
        Lane direction [rad] for every cell; default: chosen per cell by :func:`lane_angle`.
    closed : bool
        Return to the first waypoint at the end.
    slack : float
        ``R = R_c (1 - slack)``, in ``[0, 0.5)``.
    start : Pose, optional
        Robot start: the first cell is the one nearest to it.

    Returns
    -------
    LanePatrol

    Raises
    ------
    InvalidParameterError
        Non-positive radius, negative turning radius, slack out of range.

    Examples
    --------
    >>> import shapely
    >>> p = plan_lanes(shapely.box(0, 0, 30, 20), 2.0, min_turning_radius=0.7)
    >>> p.metrics()["lanes"], p.cells[0].pattern
    (4, 'boustrophedon')
    """
    t0 = time.perf_counter()
    rc = positive(radius, "radius", unit="m")
    rmin = nonnegative(min_turning_radius, "min_turning_radius", unit="m")
    slack = float(slack)
    if not (math.isfinite(slack) and 0.0 <= slack < 0.5):
        raise InvalidParameterError(f"slack must lie in [0, 0.5), got {slack!r}")
    if angle is not None and not math.isfinite(float(angle)):
        raise InvalidParameterError(f"angle must be finite [rad], got {angle!r}")
    poly = getattr(region, "polygon", region)
    if not isinstance(poly, shapely.Polygon | shapely.MultiPolygon) or poly.is_empty:
        raise InvalidParameterError(
            f"region must be a Region or a shapely Polygon, got {type(region).__name__}"
        )
    r_plan = rc * (1.0 - slack)
    rt = max(TURN_FACTOR * rmin, 1e-3 * rc)
    from coverage_opt.patrol.lane_cells import convex_cells, order_cells

    cells = convex_cells(poly)
    plans: list[CellPlan] = []
    for c in cells:
        plans.append(_plan_cell(c, r_plan, rt, angle, closed and len(cells) == 1))
    plans = order_cells(plans, poly, start)
    poses: list[FloatArray] = []
    kinds: list[np.ndarray] = []
    margin = 0.5 * r_plan
    for i, p in enumerate(plans):
        if i:
            mid = _transfer(poly, poses[-1][-1], p.poses[0], margin)
            poses.append(mid)
            kinds.append(np.full(mid.shape[0] + 1, LEG_TRANSFER))
        poses.append(p.poses)
        kinds.append(p.kinds)
    if closed and len(plans) > 1:
        mid = _transfer(poly, poses[-1][-1], poses[0][0], margin)
        poses += [mid, poses[0][:1]]
        kinds.append(np.full(mid.shape[0] + 1, LEG_TRANSFER))
    all_p = np.vstack(poses)
    all_k = np.concatenate(kinds) if kinds else np.zeros(0)
    keep = np.ones(all_p.shape[0], dtype=bool)
    keep[1:] = np.hypot(*np.diff(all_p[:, :2], axis=0).T) > _MIN_LEG
    kk = all_k[keep[1:]]
    all_p = all_p[keep]
    m = all_p.shape[0]
    fixed = np.full((m, 2), np.nan)
    if m > 1:
        d = np.diff(all_p[:, :2], axis=0)
        n = np.hypot(d[:, 0], d[:, 1])
        dirs = np.arctan2(d[:, 1], d[:, 0])
        w = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
        straight = (
            (n > 0.0)
            & (np.abs(w(all_p[1:, 2] - all_p[:-1, 2])) < 1e-9)
            & (np.abs(w(dirs - all_p[:-1, 2])) < 1e-6)
        )
        # the middle leg of lead-in, straight, lead-out: its ends keep zero steering; the lead
        # legs (r_t long) are where the curvature builds up towards the arcs
        inner = np.zeros_like(straight)
        inner[1:-1] = straight[:-2] & straight[1:-1] & straight[2:]
        for k in np.flatnonzero(inner):
            fixed[k] = fixed[k + 1] = (all_p[k, 2], 0.0)
    return LanePatrol(
        mode="lanes",
        poses=frozen(all_p),
        gears=frozen(np.ones(max(m - 1, 0), dtype=np.int8)),
        kinds=frozen(np.asarray(kk, dtype=np.int8)),
        route=frozen(np.arange(m)),
        order=frozen(np.arange(m)),
        cells=tuple(plans),
        closed=bool(closed),
        radius=rc,
        plan_radius=r_plan,
        turn_radius=rt,
        length=_design_length(all_p),
        seconds=time.perf_counter() - t0,
        fixed_states=frozen(fixed),
    )
