"""Geometry of the lane patrol (:mod:`coverage_opt.patrol.lanes`): the lane frame, the boundary
ring at its depth, the lane rows of a cell, the lane angle search and the designed turns
between lanes (arcs of radius ``r_t`` split in waypoints at most :data:`ARC_STEP` apart)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from shapely import affinity

from coverage_opt.patrol.common import wrap
from coverage_opt.types import FloatArray

__all__ = [
    "LEG_LANE",
    "LEG_TURN",
    "LEG_RING",
    "LEG_TRANSFER",
    "ARC_STEP",
    "TURN_CLEARANCE",
    "MIN_LEG",
    "to_frame",
    "poses_to_world",
    "ring_depth",
    "ring_poses",
    "ring_path",
    "direction",
    "lane_rows",
    "lane_angle",
    "fit_turn",
    "fillet_join",
]

LEG_LANE = 0
"""Leg kind: along a lane."""
LEG_TURN = 1
"""Leg kind: a turn between two lanes."""
LEG_RING = 2
"""Leg kind: on the boundary ring, or joining it."""
LEG_TRANSFER = 3
"""Leg kind: from one cell to the next."""

TURN_CLEARANCE = 0.04
"""Designed turn waypoints stay this many ``r_t`` inside the cell (lanes are shortened at that
end otherwise); 0.04 keeps the 100 m x 60 m field's turns (apex 0.045 ``r_t`` inside) as
designed."""

ARC_STEP = math.pi / 6
"""Largest heading change [rad] between two waypoints on a designed arc."""

_ANGLE_STEP = math.radians(1.0)
_COARSE_STEP = math.radians(4.0)
MIN_LEG = 1e-6
"""Shortest leg kept [m]."""


def _rot(theta: float) -> FloatArray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def to_frame(geom: Any, angle: float) -> Any:
    """``geom`` in the lane frame (lanes along x): rotated by ``-angle`` about the origin."""
    return affinity.rotate(geom, -angle, origin=(0.0, 0.0), use_radians=True)


def poses_to_world(poses: FloatArray, angle: float) -> FloatArray:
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


def ring_poses(cell: Any, depth: float, rc: float) -> tuple[FloatArray, Any] | None:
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
            if not poses or math.hypot(p[0] - poses[-1][0], p[1] - poses[-1][1]) > MIN_LEG:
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


def ring_path(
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


def direction(h: float) -> FloatArray:
    return np.array([math.cos(h), math.sin(h)])


# ====================================================================== lanes of a cell
def lane_rows(inner_f: Any, radius: float) -> list[tuple[float, float, float]]:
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
            est = _estimate(lane_rows(to_frame(inner, a), radius), turn_radius)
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
    if abs(xe - end[0]) > MIN_LEG:
        pts.append((xe, end[1], end[2]))
    r = min(rt, 0.5 * lat)  # the pattern keeps lat >= 2 rt
    pts += _arc(xe, end[1] + sgn * r, r, out, sgn, 0.0, 0.5 * math.pi, False)
    # second quarter: centre (xe, y2 - sgn r), same parametrisation shifted by pi/2
    pts += _arc(xe, start[1] - sgn * r, r, out, sgn, 0.5 * math.pi, math.pi,
                lat > 2.0 * r + MIN_LEG)
    if abs(xe - start[0]) <= MIN_LEG:
        pts = pts[:-1]  # the arc ends at the lane start itself
    return pts


def fit_turn(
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


def fillet_join(
    pose: FloatArray, into: bool, line: Any, rt: float
) -> tuple[FloatArray, list[tuple[float, float, float]], float] | None:
    """A join between a lane and the ring (counter-clockwise, dense ``line``) on one arc of
    radius ``rt`` tangent to both, turning left (lane frame).

    ``into`` False: from the lane end ``pose`` onto the ring; True: from the ring into the lane
    start ``pose``. The lane's line meets the ring at ``I``; the arc is tangent to the lane
    ``rt tan(delta / 2)`` before ``I`` (``delta``: the heading change) and to the ring as far
    after it, so the lane end (start) moves to its tangent point ``A`` along the lane: back when
    the ring is nearer than that, out when farther (:func:`~coverage_opt.patrol.lanes.plan_lanes`
    uses it only in the first case). Without it the join is one leg that turns the heading by
    ``delta`` over about ``R`` across, tighter than ``r_t`` when ``R < r_t``, and the route's
    legs swing out of the lane before it (0.10-0.15 m on the 100 m x 60 m field, where R = 2.45 m,
    r_t = 3.125 m: a point between the two joined lanes 4.5 cm short of ``R_c``).

    Returns
    -------
    (A, arc, s) or None
        ``A`` ``(x, y, theta)`` the new lane end (start), ``arc`` the waypoints strictly between
        ``A`` and the ring's tangent point, in driving order, and ``s`` the ring arc length of
        that tangent point; ``None`` when the lane's line does not meet the ring, the turn is
        not a left turn of 15-165 degrees, or the ring is not straight where the arc meets it.
    """
    h = float(pose[2])
    u = direction(h)
    p0 = np.asarray(pose[:2], dtype=float)
    sign = -1.0 if into else 1.0
    reach = 4.0 * (rt + line.length)
    ray = shapely.LineString([p0, p0 + sign * reach * u])
    hit = ray.intersection(line)
    if hit.is_empty:
        return None
    pts = shapely.get_coordinates(hit)
    i_pt = pts[np.argmin(np.hypot(*(pts - p0).T))]
    s_i = line.project(shapely.Point(*i_pt))
    h2 = _ring_pose_at(line, s_i)[2]
    delta = wrap((h - h2) if into else (h2 - h))
    if not (math.radians(15.0) < delta < math.radians(165.0)):
        return None
    t = rt * math.tan(0.5 * delta)
    u2 = direction(h2)
    if into:
        b_pt, a_pt, h_from = i_pt - t * u2, i_pt + t * u, h2
    else:
        a_pt, b_pt, h_from = i_pt - t * u, i_pt + t * u2, h
    s_b = line.project(shapely.Point(*b_pt))
    # the ring must be the straight line through I where the arc meets it
    if line.distance(shapely.Point(*b_pt)) > 1e-6 * max(rt, 1.0) or abs(
        wrap(_ring_pose_at(line, s_b)[2] - h2)
    ) > 1e-3:
        return None
    start = b_pt if into else a_pt
    left = direction(h_from + 0.5 * math.pi)
    cx, cy = start + rt * left
    k = max(1, math.ceil(delta / ARC_STEP - 1e-9))
    arc = []
    for j in range(1, k):
        psi = h_from + delta * j / k
        arc.append((cx + rt * math.sin(psi), cy - rt * math.cos(psi), psi))
    return np.array([a_pt[0], a_pt[1], h]), arc, float(s_b)
