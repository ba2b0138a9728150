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
``r_t`` (:func:`turn_radius`: 1.6 ``r_min`` while that is at most ``R / 2``, never below 1.25
``r_min``) leaves room for continuous curvature.

The lane angle is chosen by search (:func:`lane_angle`): every 4 degrees in ``[0, 180)`` and
every edge direction of the cell, then every degree around the best, by the estimated length of
lanes plus turns (the ring's length does not depend on the angle). Non-convex regions and holes
are split into convex cells first (:mod:`coverage_opt.patrol.lane_cells`), which are ordered
greedily by the transfer from the end of one to the start of the next. The cells are the default
sweep's (the long side of the region's minimum-area rectangle) unless one of them is thinner than
two lanes (``2 R``, :func:`~coverage_opt.patrol.lane_cells.cell_width`); then every sweep of
:func:`~coverage_opt.patrol.lane_cells.sweep_angles` (the edge directions) is planned and the one
with the fewest thin cells, the shortest design among them, is kept (the field with the pond: 6
cells, two 1 m slivers, along x; 4 cells at least 8 m wide along the pond's short edges). Of
the cells' greedy orders with and without entering ring-only cells anywhere on their rings
(:func:`~coverage_opt.patrol.lane_cells.order_cells`) the shorter design is kept.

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
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import shapely

from coverage_opt.errors import InvalidParameterError
from coverage_opt.patrol.common import frozen
from coverage_opt.patrol.lane_geometry import (
    ARC_STEP,
    LEG_LANE,
    LEG_RING,
    LEG_TRANSFER,
    LEG_TURN,
    MIN_LEG,
    TURN_CLEARANCE,
    direction,
    fillet_join,
    fit_turn,
    lane_angle,
    lane_rows,
    poses_to_world,
    ring_depth,
    ring_path,
    ring_poses,
    to_frame,
)
from coverage_opt.types import FloatArray, IntArray, Pose
from coverage_opt.validate import nonnegative, positive

__all__ = [
    "LANE_SLACK",
    "ARC_STEP",
    "TURN_CLEARANCE",
    "CORNER_MARGIN",
    "RING_CORNER_FACTORS",
    "RING_DEPTH_KEEP",
    "TURN_FACTOR",
    "GENTLE_TURN_FACTOR",
    "turn_radius",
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
"""Tightest designed turn radius in minimum turning radii: the route search keeps 10 % of the
steering limit in reserve (:class:`~coverage_opt.motion.route_eval.RouteContext`), and the
polynomial legs need a little more curvature than the arc they follow."""

GENTLE_TURN_FACTOR = 1.6
"""Designed turn radius in minimum turning radii where it costs little (:func:`turn_radius`):
less steering to build up and unwind at the rate limit, so the turns are driven with less
slow-down (measured on the seven built-in regions, R_c = 3 m, r_min = 0.71 m: time to certified
100 % 8-23 % shorter than with 1.25, executed length from 18 % shorter to 3 % longer)."""


def turn_radius(r_plan: float, rmin: float) -> float:
    """The designed turn radius [m]: :data:`GENTLE_TURN_FACTOR` ``r_min`` as long as it is at
    most half the planning radius ``R`` (the ring's corner arcs then cost the ring little depth),
    never below :data:`TURN_FACTOR` ``r_min`` (nor below ``1e-3 R``).

    Examples
    --------
    >>> round(turn_radius(2.94, 0.71), 3)  # the small robot, R_c = 3 m: the gentle turn
    1.136
    >>> round(turn_radius(2.45, 2.5), 3)  # r_min = R_c: the tightest drivable turn
    3.125
    """
    return max(TURN_FACTOR * rmin, min(GENTLE_TURN_FACTOR * rmin, 0.5 * r_plan), 1e-3 * r_plan)

RING_CORNER_FACTORS: tuple[float, ...] = (1.6, 1.3, 1.0)
"""Corner radii of a cell's ring in designed turn radii ``r_t``, tried in this order: the first
that gives the cell as many lanes (and the same pattern) as ``r_t`` corners is used. A larger
corner arc costs the ring depth (:func:`ring_depth`), so the inner part grows; while that adds
no lane it only makes the ring's corners gentler, and a corner of ``r_t`` is where the ring's
legs slow down at the steering-rate limit (measured on the built-in regions, R_c = 3 m, small
robot, planned route durations: rectangle 147.3 -> 142.8 s, pentagon 171.5 -> 154.3 s, L-shape
184.6 -> 176.0 s at 1.6; the U-courtyard's ring-only cells 223.0 -> 193.9 s at 1.3, at 1.6 they
get lanes; the rotated rectangle gets a lane at 1.3 and keeps ``r_t``). A cell whose ring
disappears with the larger arcs (too thin for them) keeps ``r_t``."""

RING_DEPTH_KEEP = 0.75
"""A gentler ring corner (:data:`RING_CORNER_FACTORS`) is used only while the ring keeps this
fraction of the depth it has with ``r_t`` corners: at sharp corners the depth falls fast with
the corner radius and the ring runs close to the boundary (the built-in triangle, depth 0.58 m
with ``r_t`` corners, 0.19 m with 1.6 ``r_t``: executed 182.6 m instead of 158.6 m, certified
at 207.5 s instead of 177.3 s, the closed loop's legs rejoining the route)."""

CORNER_MARGIN = 0.02
"""The ring passes the corners this fraction of ``R`` closer than ``R`` (on top of the slack):
the corners are the only places where the design has no other spare distance, and the
polynomial legs across a corner arc do not follow it exactly."""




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
    curvature : numpy.ndarray, shape (M,)
        Signed curvature of the designed guide-point curve at every waypoint [1/m]: the mean
        of its two legs' arcs (a leg's arc is tangent to its start heading through its end;
        0 on straight pieces, ``+-1 / r_t`` inside a designed arc, half that at its ends).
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
    curvature: FloatArray

    def route_headings(self, wheelbase: float) -> FloatArray:
        """First guess of the robot's heading at every waypoint for the route search [rad]:
        the designed tangent turned by ``-asin(kappa l / 2)`` (``kappa``: :attr:`curvature`,
        ``l``: ``wheelbase`` [m]). The guide point, ``l / 2`` ahead of the rear axle, runs on a
        circle of radius ``r`` at ``asin(l / 2r)`` to the left of the heading in a left turn;
        the tangent itself is that far off, which the search's coarse first grid (0.3 rad
        steps) can turn into a poor local optimum (on the 100 m x 60 m field, r_t = 3.125 m:
        the tangents left 3 of its 9 turns over the steering limit, 0.3995 > 0.3805 rad;
        this guess none)."""
        l = positive(wheelbase, "wheelbase", unit="m")  # noqa: E741 - the paper's symbol
        k = np.clip(np.asarray(self.curvature, dtype=float) * (0.5 * l), -1.0, 1.0)
        th = np.asarray(self.poses[:, 2], dtype=float) - np.arcsin(k)
        return (th + np.pi) % (2.0 * np.pi) - np.pi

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
def _plan_cell(cell: Any, radius: float, rt: float, angle: float | None,
               closed: bool) -> CellPlan:
    """Ring and lanes of one convex cell (world frame), with the gentlest ring corners of
    :data:`RING_CORNER_FACTORS` that keep the cell's lanes, pattern and ring as with ``r_t``
    corners and at least :data:`RING_DEPTH_KEEP` of its ring depth (which must be positive:
    every corner reached)."""
    plan = _plan_cell_with(cell, radius, rt, angle, closed, rt)
    ring = bool(np.any(np.asarray(plan.kinds) == LEG_RING))
    for f in RING_CORNER_FACTORS:
        if f <= 1.0 or not ring:
            break
        other = _plan_cell_with(cell, radius, rt, angle, closed, f * rt)
        if (other.lanes == plan.lanes and other.pattern == plan.pattern
                and other.ring_depth >= RING_DEPTH_KEEP * plan.ring_depth > 0.0
                and bool(np.any(np.asarray(other.kinds) == LEG_RING))):
            return other
    return plan


def _plan_cell_with(cell: Any, radius: float, rt: float, angle: float | None,
                    closed: bool, rc: float) -> CellPlan:
    """Ring (corner arcs of radius ``rc``) and lanes (turns of radius ``rt``) of one convex
    cell (world frame)."""
    depth = min(ring_depth(cell, radius * (1.0 - CORNER_MARGIN), rc), radius)
    d = max(depth, 0.0)
    big = d + radius
    inner = cell.buffer(-big, join_style="mitre")
    a = lane_angle(inner, radius, rt) if angle is None else float(angle)
    cell_f = to_frame(cell, a)
    inner_f = to_frame(inner, a)
    rows = lane_rows(inner_f, radius)
    ring = ring_poses(cell_f, d, rc)
    poses: list[tuple[float, float, float]] = []
    kinds: list[int] = []

    def add(p: tuple[float, float, float], kind: int) -> None:
        if poses and math.hypot(p[0] - poses[-1][0], p[1] - poses[-1][1]) <= MIN_LEG:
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
            target = pose[:2] - step * direction(h) + step * direction(h + 0.5 * math.pi)
        else:  # leave the lane end turning left onto the ring
            target = pose[:2] + step * direction(h) + step * direction(h + 0.5 * math.pi)
        s = line.project(shapely.Point(*target))
        return float(s), line.length

    def ring_lap(frm: FloatArray | None, to: FloatArray | None, full: bool,
                 fillet_in: bool = True) -> FloatArray | None:
        """Drive from the lane end ``frm`` (or the ring) along the ring to the lane start
        ``to`` (or around); lane-ring joins on one arc of ``r_t`` where it fits
        (:func:`fillet_join`: ``frm``'s lane end moved in ``poses``). Returns the lane start to
        use (``to`` or the fillet's)."""
        if ring is None:
            if frm is not None and to is not None:
                add(tuple(to), LEG_TRANSFER)
            return to
        pts, line = ring
        out_j = _fillet(frm, False) if frm is not None else None
        in_j = _fillet(to, True) if (to is not None and fillet_in) else None
        if out_j is not None:
            a_pt, arc, s0 = out_j
            _move_lane_end(a_pt)
            for p in arc:
                add(p, LEG_RING)
        else:
            s0 = join(frm, False)[0] if frm is not None else None
        if in_j is not None:
            s1 = in_j[2]
        else:
            s1 = join(to, True)[0] if to is not None else None
        if s0 is None:
            s0 = s1 if s1 is not None else 0.0
        if s1 is None:
            s1 = s0
        path = ring_path(pts, line, s0, s1, full)
        for p in path:
            add(p, LEG_RING)
        if in_j is not None:
            for p in in_j[1]:
                add(p, LEG_RING)
            to = in_j[0]
        if to is not None:
            add(tuple(to), LEG_RING)
        return to

    def _fillet(pose: FloatArray, into: bool) -> Any:
        """:func:`fillet_join` where the ring is nearer to the lane end (start) than the arc
        needs (the one-leg join would be tighter than ``r_t``; farther, it is gentler and the
        lane is kept as designed), the lane kept at least ``2 MIN_LEG`` long (its other end:
        the lane's row) and its new end inside the cell."""
        assert ring is not None
        got = fillet_join(pose, into, ring[1], rt)
        if got is None:
            return None
        a_pt = got[0]
        shift = (a_pt[0] - float(pose[0])) * math.cos(float(pose[2]))  # along the lane [m]
        if (shift >= 0.0) if not into else (shift <= 0.0):
            return None  # the lane would get longer: the ring is far enough for the old join
        y = float(pose[1])
        row = next((r for r in rows if abs(r[0] - y) <= 1e-9 * max(1.0, abs(y))), None)
        if row is None:
            return None
        other = row[1] if math.cos(float(pose[2])) > 0 else row[2]  # where the lane begins
        if into:
            other = row[2] if math.cos(float(pose[2])) > 0 else row[1]  # where it ends
            along = (other - a_pt[0]) * math.cos(float(pose[2]))
        else:
            along = (a_pt[0] - other) * math.cos(float(pose[2]))
        if along <= 2.0 * MIN_LEG or not cell_f.contains(shapely.Point(a_pt[0], a_pt[1])):
            return None
        return got

    def _move_lane_end(a_pt: FloatArray) -> None:
        """The last lane's end (``poses[-1]``) moved to ``a_pt`` along the lane; its lead-out
        pose dropped when it is no longer before the end."""
        poses[-1] = (float(a_pt[0]), float(a_pt[1]), float(a_pt[2]))
        if len(poses) >= 3 and (poses[-2][0] - a_pt[0]) * (poses[-3][0] - a_pt[0]) <= 0.0:
            del poses[-2]
            del kinds[-1]

    turns = 0
    forward = True
    if not rows:
        ring_lap(None, None, True)
        if ring is None:  # a tiny cell: its centroid
            c = cell_f.centroid
            add((c.x, c.y, 0.0), LEG_LANE)
    else:
        first_start, _ = lane(order[0], True)
        starts: dict[int, FloatArray] = {}  # lane starts moved by a join from the ring
        if pattern == "boustrophedon" and not closed:
            new_st = ring_lap(None, first_start, True)
            if new_st is not None:
                starts[order[0]] = first_start = new_st
        prev_end: FloatArray | None = None
        for passes, seq in enumerate((order, odd)):
            if not seq:
                continue
            if passes == 1:
                assert prev_end is not None
                # the odd pass starts at the side where the even pass ended
                forward = math.cos(prev_end[2]) < 0.0
                st, _ = lane(seq[0], forward)
                new_st = ring_lap(prev_end, st, True)
                if new_st is not None:
                    starts[seq[0]] = new_st
                turns += 2
                prev_end = None
            for k in seq:
                st, en = lane(k, forward)
                st = starts.get(k, st)
                if prev_end is not None:
                    end2, st, pts = fit_turn(prev_end, st, rt, cell_f)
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
                if lead > MIN_LEG:  # straight lead-out/in: the long leg keeps zero steering
                    dx = math.copysign(lead, en[0] - st[0])
                    add((st[0] + dx, st[1], st[2]), LEG_LANE)
                    add((en[0] - dx, en[1], en[2]), LEG_LANE)
                add(tuple(en), LEG_LANE)
                prev_end = en
                forward = not forward
        if closed:  # boustrophedon: the ring lap now; skip: the rest of the ring
            assert prev_end is not None
            ring_lap(prev_end, first_start, pattern == "boustrophedon", fillet_in=False)
            turns += 2
        elif pattern == "boustrophedon" and ring is not None:
            turns += 1
    arr = poses_to_world(np.array(poses, dtype=float), a)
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


def _design_curvature(poses: FloatArray) -> FloatArray:
    """Signed curvature [1/m] of the designed curve at every waypoint: per leg, the arc tangent
    to the start heading through the end point (``2 sin(dtheta / 2) / chord``, signed like the
    heading change ``dtheta``); at a waypoint the mean of its legs' (one leg at the ends)."""
    m = poses.shape[0]
    if m < 2:
        return np.zeros(m)
    d = np.diff(poses[:, :2], axis=0)
    chord = np.hypot(d[:, 0], d[:, 1])
    turn = (np.diff(poses[:, 2]) + np.pi) % (2 * np.pi) - np.pi
    leg = np.where(chord > 0.0, 2.0 * np.sin(0.5 * turn) / np.maximum(chord, 1e-300), 0.0)
    out = np.empty(m)
    out[0], out[-1] = leg[0], leg[-1]
    out[1:-1] = 0.5 * (leg[:-1] + leg[1:])
    return out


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
        :func:`turn_radius` (1.25-1.6 ``r_min``).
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
    rt = turn_radius(r_plan, rmin)
    from coverage_opt.patrol.lane_cells import cell_width, convex_cells, is_convex, sweep_angles

    # the default sweep unless it cuts cells thinner than 2 R; then every sweep of
    # lane_cells.sweep_angles: the fewest thin cells, the shortest design among them
    best: tuple[tuple[int, float], LanePatrol] | None = None
    one = poly.geom_type != "Polygon" or is_convex(poly)
    for i, sweep in enumerate([None] if one else sweep_angles(poly)):
        cells = convex_cells(poly, sweep)
        if i and not all(is_convex(c) for c in cells):
            continue  # ordinates within rounding of a cut leave a piece joined by a sliver
        thin = sum(cell_width(c) < 2.0 * r_plan for c in cells)
        for rings in (False, True) if len(cells) > 1 else (False,):  # the shorter order
            got = _assemble(poly, cells, rc, r_plan, rt, angle, closed, start, rings)
            if best is None or (thin, got.length) < best[0]:
                best = ((thin, got.length), got)
        if i == 0 and thin == 0:
            break
    assert best is not None
    return replace(best[1], seconds=time.perf_counter() - t0)


def _assemble(poly: Any, cells: list[Any], rc: float, r_plan: float, rt: float,
              angle: float | None, closed: bool, start: Pose | None,
              rings: bool) -> LanePatrol:
    """The lane patrol of ``poly`` from its convex ``cells`` (:func:`plan_lanes`; ``rings``:
    :func:`~coverage_opt.patrol.lane_cells.order_cells`')."""
    from coverage_opt.patrol.lane_cells import order_cells, transfer_poses

    plans: list[CellPlan] = []
    for c in cells:
        plans.append(_plan_cell(c, r_plan, rt, angle, closed and len(cells) == 1))
    plans = order_cells(plans, poly, start, rings=rings)
    poses: list[FloatArray] = []
    kinds: list[np.ndarray] = []
    margin = 0.5 * r_plan
    for i, p in enumerate(plans):
        if i:
            mid = transfer_poses(poly, poses[-1][-1], p.poses[0], margin)
            poses.append(mid)
            kinds.append(np.full(mid.shape[0] + 1, LEG_TRANSFER))
        poses.append(p.poses)
        kinds.append(p.kinds)
    if closed and len(plans) > 1:
        mid = transfer_poses(poly, poses[-1][-1], poses[0][0], margin)
        poses += [mid, poses[0][:1]]
        kinds.append(np.full(mid.shape[0] + 1, LEG_TRANSFER))
    all_p = np.vstack(poses)
    all_k = np.concatenate(kinds) if kinds else np.zeros(0)
    keep = np.ones(all_p.shape[0], dtype=bool)
    keep[1:] = np.hypot(*np.diff(all_p[:, :2], axis=0).T) > MIN_LEG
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
        seconds=0.0,
        fixed_states=frozen(fixed),
        curvature=frozen(_design_curvature(all_p)),
    )
