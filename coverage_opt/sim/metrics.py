"""Metrics of an executed run, computed independently of the planners.

* :func:`clearance_check` -- the true constraint (2) on the guide point,
  ``|O(t) - O_i(t)| >= r0 + r_i``, densely: at every executed sample and, between two samples,
  at the closest approach of the two linearly interpolated motions (closed form). It uses the
  obstacles' *true* schedules (:meth:`~coverage_opt.trajectory.obstacles.Obstacle.position`), never
  what the
  planner predicted, and shares no code with the constraint builders or the solver verifier.
* :func:`coverage_timeline` -- eq. (1) corrected: a point q of the region is covered at time t
  once ``min_{s <= t} |q - O(s)| <= R_c``. The fraction at t is a **proved lower bound**: the
  region intersected with buffers that lie inside the union of the ``R_c``-disks of the executed
  samples up to t (chords buffered by ``R_c - c/2``, ``c`` the longest chord of the piece;
  circles replaced by *inscribed* ``4 * quad_segs``-gons), see
  :mod:`coverage_opt.cover.path_certificate`.
* :func:`certified_cover_time` -- time to certified 100 %: the first sample at which those
  buffers cover the region (GEOS ``covers``), by bisection over chunks of samples
  (:func:`coverage_opt.cover.path_certificate.first_covered`); sound for any curve through the
  samples, fast on long runs. Used by the simulation for every patrol mode; when it fails but
  the exact certificate on the thinned samples (:func:`final_radius_bound`) is within ``R_c``
  (a path with less spare than the buffers give away), :func:`exact_cover_time` finds the time
  by bisection with that certificate (about ``log2 K`` calls; slow on long lane runs).
* :func:`coverage_complete_time` -- the same question answered with the exact point
  certificate (issue 2) on sample prefixes: exact for the samples, but Qhull is slow on the
  nearly collinear samples of lanes; kept for callers that pass their own radius function.
* :func:`drive_metrics` -- drivability of the executed run (issue 13): executed / planned
  length, peak ``|phi|`` and ``|u2|`` at the samples against the robot's limits, the share of
  re-plans without a feasible answer, holds and the time stood still (measured on the executed
  samples: no motion and zero inputs), the largest distance of the guide point outside ``Omega``
  (exact, shapely), and the planned route's own numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.dubins_chain import dubins_chain
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import FloatArray
from coverage_opt.validate import nonnegative, positive

__all__ = [
    "ClearanceReport",
    "clearance_check",
    "coverage_timeline",
    "coverage_complete_time",
    "certified_cover_time",
    "final_radius_bound",
    "exact_cover_time",
    "path_length",
    "hold_time",
    "drive_metrics",
    "HOLD_KINDS",
]

HOLD_KINDS = ("hold", "hold_unsafe", "straighten")
"""Fallback kinds during which the robot stands (counted in ``holds``)."""


@dataclass(frozen=True, slots=True, eq=False)
class ClearanceReport:
    """Result of :func:`clearance_check`; reports compare by identity (they hold arrays).

    Attributes
    ----------
    clearance : numpy.ndarray, shape (K,)
        At each sample, the least ``|O - O_i| - (r0 + r_i)`` over the obstacles [m]
        (``+inf`` without obstacles).
    min_clearance : float
        Least clearance over the whole run, including between samples [m].
    min_time : float
        When it occurs [s].
    min_obstacle : int
        Index of the obstacle concerned (``-1`` without obstacles).
    per_obstacle : numpy.ndarray, shape (M,)
        Least clearance to each obstacle [m].
    collisions : int
        Number of maximal time intervals during which some clearance is negative.
    collision_time : float
        Total time spent with negative clearance [s].
    collision_intervals : tuple of (float, float)
        Those intervals [s] (exact for motions linear between samples).
    """

    clearance: FloatArray
    min_clearance: float
    min_time: float
    min_obstacle: int
    per_obstacle: FloatArray
    collisions: int
    collision_time: float
    collision_intervals: tuple[tuple[float, float], ...] = ()

    @property
    def collision(self) -> bool:
        """True iff constraint (2) is violated anywhere (``min_clearance < 0``)."""
        return self.min_clearance < 0.0


def _check_samples(t: ArrayLike, xy: ArrayLike) -> tuple[FloatArray, FloatArray]:
    t = np.asarray(t, dtype=float)
    xy = np.asarray(xy, dtype=float)
    if t.ndim != 1 or xy.shape != (t.size, 2) or t.size < 1:
        raise InvalidParameterError(
            f"need times of shape (K,) and points of shape (K, 2), got {t.shape} and {xy.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy))):
        raise InvalidParameterError("times and points must be finite")
    if np.any(np.diff(t) < 0.0):
        raise InvalidParameterError("times must be non-decreasing")
    return t, xy


def clearance_check(
    t: ArrayLike,
    xy: ArrayLike,
    obstacles: Sequence[Obstacle],
    robot_radius: float,
) -> ClearanceReport:
    """Check constraint (2) on an executed guide-point path against the obstacles' true motion.

    Parameters
    ----------
    t : array_like, shape (K,)
        Sample times [s], non-decreasing.
    xy : array_like, shape (K, 2)
        Guide-point positions at those times [m].
    obstacles : sequence of Obstacle
        With their true schedules.
    robot_radius : float
        ``r0`` [m].

    Returns
    -------
    ClearanceReport

    Notes
    -----
    Between two samples both motions are taken as linear (the robot's chord and the obstacle's
    straight move; an obstacle velocity change inside the interval, or the path's curvature,
    make this an approximation of order ``dt^2``), and the closest approach of the two segments
    is computed in closed form.

    Examples
    --------
    >>> ob = Obstacle((5.0, 1.0), 0.2)
    >>> rep = clearance_check([0.0, 10.0], [[0.0, 0.0], [10.0, 0.0]], [ob], 0.5)
    >>> round(rep.min_clearance, 12), rep.min_time, rep.collision  # 1 - 0.7, at x = 5
    (0.3, 5.0, False)
    """
    t, xy = _check_samples(t, xy)
    r0 = nonnegative(robot_radius, "robot_radius", unit="m")
    m = len(obstacles)
    if m == 0:
        return ClearanceReport(
            clearance=np.full(t.size, np.inf),
            min_clearance=math.inf,
            min_time=math.nan,
            min_obstacle=-1,
            per_obstacle=np.empty(0),
            collisions=0,
            collision_time=0.0,
        )
    pos = np.stack([ob.position(t) for ob in obstacles], axis=1)  # (K, M, 2)
    radii = np.array([ob.radius for ob in obstacles]) + r0
    rel = xy[:, None, :] - pos  # (K, M, 2)
    dist = np.linalg.norm(rel, axis=2)
    clr = dist - radii  # (K, M)
    best = clr.copy()
    best_t = np.broadcast_to(t[:, None], clr.shape).copy()
    if t.size > 1:
        d0, d1 = rel[:-1], rel[1:]
        delta = d1 - d0
        dd = np.einsum("kmi,kmi->km", delta, delta)
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(dd > 0.0, -np.einsum("kmi,kmi->km", d0, delta) / dd, 0.0)
        s = np.clip(s, 0.0, 1.0)
        closest = np.linalg.norm(d0 + s[..., None] * delta, axis=2) - radii
        ts = t[:-1, None] + s * (t[1:] - t[:-1])[:, None]
        better = closest < best[:-1]
        best[:-1] = np.where(better, closest, best[:-1])
        best_t[:-1] = np.where(better, ts, best_t[:-1])
    flat = int(np.argmin(best))
    k, j = divmod(flat, m)
    per_sample = clr.min(axis=1)
    intervals = _collision_intervals(t, rel, radii, best)
    return ClearanceReport(
        clearance=per_sample,
        min_clearance=float(best[k, j]),
        min_time=float(best_t[k, j]),
        min_obstacle=int(j),
        per_obstacle=best.min(axis=0),
        collisions=len(intervals),
        collision_time=float(sum(b - a for a, b in intervals)),
        collision_intervals=tuple(intervals),
    )


def _collision_intervals(
    t: FloatArray, rel: FloatArray, radii: FloatArray, best: FloatArray
) -> list[tuple[float, float]]:
    """Maximal time intervals with negative clearance (linear motion between samples)."""
    pieces: list[tuple[float, float]] = []
    if t.size == 1:
        if np.any(best[0] < 0.0):
            pieces.append((float(t[0]), float(t[0])))
        return pieces
    for k, jj in zip(*np.nonzero(best[:-1] < 0.0), strict=True):
        d0, delta = rel[k, jj], rel[k + 1, jj] - rel[k, jj]
        a2 = float(delta @ delta)
        a1 = 2.0 * float(d0 @ delta)
        a0 = float(d0 @ d0) - float(radii[jj]) ** 2
        if a2 == 0.0:
            lo, hi = (0.0, 1.0) if a0 < 0.0 else (1.0, 0.0)
        else:
            disc = a1 * a1 - 4.0 * a2 * a0
            if disc <= 0.0:
                continue
            root = math.sqrt(disc)
            lo, hi = max((-a1 - root) / (2 * a2), 0.0), min((-a1 + root) / (2 * a2), 1.0)
        if hi > lo:
            span = float(t[k + 1] - t[k])
            pieces.append((float(t[k]) + lo * span, float(t[k]) + hi * span))
    pieces.sort()
    merged: list[tuple[float, float]] = []
    for a, b in pieces:
        if merged and a <= merged[-1][1] + 1e-12:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def path_length(xy: ArrayLike) -> float:
    """Length of a polyline [m].

    Examples
    --------
    >>> path_length([[0, 0], [3, 4], [3, 5]])
    6.0
    """
    xy = np.asarray(xy, dtype=float)
    if xy.shape[0] < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))


def _piece(xy: FloatArray, radius: float, quad_segs: int):
    """A polygon inside the union of the samples' ``radius``-disks (chord buffers of radius
    ``radius - c_max / 2`` per piece, long chords split off, inscribed polygons:
    :func:`coverage_opt.cover.path_certificate.proved_region`)."""
    from coverage_opt.cover.path_certificate import proved_region

    return proved_region(xy, radius, quad_segs=quad_segs)


def coverage_timeline(
    region,
    t: ArrayLike,
    xy: ArrayLike,
    radius: float,
    eval_times: ArrayLike | None = None,
    *,
    n_eval: int = 200,
    quad_segs: int = 32,
) -> tuple[FloatArray, FloatArray]:
    """Covered fraction of the region against time, eq. (1) corrected.

    Parameters
    ----------
    region : shapely Polygon (or MultiPolygon)
        The region ``Omega``.
    t, xy : array_like
        Executed samples: times [s] (non-decreasing) and guide-point positions [m].
    radius : float
        Coverage radius ``R_c`` [m].
    eval_times : array_like, optional
        Times at which to report the fraction; default ``n_eval`` equally spaced instants over
        ``[t[0], t[-1]]``.
    quad_segs : int
        Buffer resolution: circles become inscribed ``4 * quad_segs``-gons.

    Returns
    -------
    times, fraction : numpy.ndarray
        ``fraction[i]`` = area(region covered by the path up to ``times[i]``) / area(region).

    Examples
    --------
    Samples 0.01 m apart along the middle of a 4 m x 1 m box: proved fully covered at the end
    (the chord allowance ``c / 2 = 0.005`` m and the polygons are well within the slack).

    >>> import shapely
    >>> sq = shapely.box(0.0, 0.0, 4.0, 1.0)
    >>> x = np.linspace(0.0, 4.0, 401)
    >>> xy = np.column_stack([x, np.full_like(x, 0.5)])
    >>> tt, f = coverage_timeline(sq, x, xy, 1.0, [0.0, 4.0])
    >>> bool(f[0] < 0.25), bool(abs(f[1] - 1.0) < 1e-12)
    (True, True)

    Two samples 4 m apart prove nothing between them (the path could be any curve):

    >>> float(coverage_timeline(sq, [0.0, 4.0], [[0.0, 0.5], [4.0, 0.5]], 1.0, [4.0])[1][0])
    0.0
    """

    t, xy = _check_samples(t, xy)
    radius = positive(radius, "radius", unit="m")
    area = float(region.area)
    if not area > 0.0:
        raise InvalidParameterError("region must have positive area")
    if eval_times is None:
        eval_times = np.linspace(t[0], t[-1], max(int(n_eval), 2))
    eval_times = np.asarray(eval_times, dtype=float)
    if np.any(np.diff(eval_times) < 0.0):
        raise InvalidParameterError("eval_times must be non-decreasing")
    # index of the last sample at or before each evaluation time
    last = np.searchsorted(t, eval_times, side="right") - 1
    covered = None
    fractions = np.zeros(eval_times.size)
    done = -1  # samples [0, done] are in `covered`
    for i, k in enumerate(last):
        if k < 0:
            fractions[i] = 0.0
            continue
        if k > done:
            lo = max(done, 0)
            piece = _piece(xy[lo : k + 1], radius, quad_segs).intersection(region)
            covered = piece if covered is None else covered.union(piece)
            done = int(k)
        fractions[i] = 0.0 if covered is None else min(covered.area / area, 1.0)
    return eval_times, fractions


def coverage_complete_time(
    t: ArrayLike,
    xy: ArrayLike,
    radius: float,
    coverage_radius: Callable[[FloatArray], float],
    *,
    rtol: float = 1e-9,
) -> tuple[float | None, float]:
    """First sample time at which the samples so far cover the region exactly.

    Parameters
    ----------
    t, xy : array_like
        Executed samples.
    radius : float
        ``R_c`` [m].
    coverage_radius : callable
        ``points (n, 2) -> float``: the exact coverage radius of the region with respect to the
        given points (the issue-2 certificate), i.e. the largest distance from a point of the
        region to its nearest given point [m].
    rtol : float
        Relative tolerance on ``R_c`` (the samples reach the waypoints up to the integration
        error).

    Returns
    -------
    time, final_radius : (float or None, float)
        The time (``None`` if the whole run does not cover the region) and the coverage radius
        of all samples [m].
    """
    t, xy = _check_samples(t, xy)
    limit = float(radius) * (1.0 + rtol)
    final = float(coverage_radius(xy))
    if final > limit:
        return None, final
    lo, hi = 0, t.size - 1  # invariant: samples[:hi+1] cover; samples[:lo] may not
    if float(coverage_radius(xy[:1])) <= limit:
        return float(t[0]), final
    lo = 1
    while lo < hi:
        mid = (lo + hi) // 2
        if float(coverage_radius(xy[: mid + 1])) <= limit:
            hi = mid
        else:
            lo = mid + 1
    return float(t[hi]), final


def certified_cover_time(region: Any, t: ArrayLike, xy: ArrayLike, radius: float) -> float | None:
    """First sample time [s] at which the executed samples prove the region covered within
    ``radius`` (:func:`coverage_opt.cover.path_certificate.first_covered`); ``None`` if never.

    Examples
    --------
    >>> import shapely
    >>> t = np.linspace(0.0, 12.0, 241)
    >>> xy = np.column_stack([t - 1.0, np.full_like(t, 0.5)])  # along a 10 x 1 strip
    >>> round(certified_cover_time(shapely.box(0, 0, 10, 1), t, xy, 1.0), 2)  # x = 10 - 0.84
    10.2
    """
    from coverage_opt.cover.path_certificate import first_covered

    t, xy = _check_samples(t, xy)
    return first_covered(region, t, xy, radius)


def _thinned(xy: ArrayLike, spacing: float) -> tuple[FloatArray, np.ndarray]:
    """The executed samples (consecutive duplicates dropped) thinned to about ``spacing`` [m]
    of path between kept samples (the last one kept), and their indices into ``xy``."""
    from coverage_opt.cover.path_certificate import path_samples

    pts, idx = path_samples(np.asarray(xy, dtype=float))
    h = positive(spacing, "spacing", unit="m")
    if pts.shape[0] > 2:
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        bins = np.floor(s / h)
        keep = np.ones(pts.shape[0], dtype=bool)
        keep[1:] = bins[1:] != bins[:-1]
        keep[-1] = True
        pts, idx = pts[keep], idx[keep]
    return pts, idx


def final_radius_bound(region: Any, xy: ArrayLike, spacing: float) -> float:
    """Upper bound [m] of the coverage radius of the region by the path through the samples:
    the exact certificate on the samples thinned to about ``spacing`` [m] of path between kept
    samples (a subset of the path, so the bound is sound; at most ``spacing / 2`` plus the
    original spacing above the path's own radius)."""
    from coverage_opt.cover.certificate import coverage_radius

    pts, _ = _thinned(xy, spacing)
    return float(coverage_radius(region, pts)[0])


def exact_cover_time(
    region: Any, t: ArrayLike, xy: ArrayLike, radius: float, spacing: float
) -> tuple[float | None, float]:
    """First sample time [s] at which the exact certificate
    (:func:`coverage_opt.cover.certificate.coverage_radius`) on the samples so far, thinned as
    in :func:`final_radius_bound`, proves every point of the region within ``radius`` of a
    sample (``None`` if the whole run does not), and the coverage radius of all kept samples
    [m] (:func:`final_radius_bound` at this ``spacing``): :func:`coverage_complete_time` on the
    kept samples.

    Sound (the kept samples are points of the path) and monotone in the prefix, found by
    bisection: about ``log2(K)`` exact certificates. The fallback of
    :func:`certified_cover_time`, whose chord buffers give away ``c / 2`` and the polygon
    rounding: a path that covers with less spare than that is proved here.
    """
    from coverage_opt.cover.certificate import coverage_radius

    tt = np.asarray(t, dtype=float).reshape(-1)
    if tt.size != np.asarray(xy).shape[0]:
        raise InvalidParameterError(
            f"need one time per sample, got {tt.size} and {np.asarray(xy).shape[0]}"
        )
    pts, idx = _thinned(xy, spacing)
    return coverage_complete_time(
        tt[idx], pts, radius, lambda p: float(coverage_radius(region, p)[0])
    )


def hold_time(t: ArrayLike, states: ArrayLike, inputs: ArrayLike) -> float:
    """Time [s] the robot stood still: intervals between samples with zero inputs at both ends
    and the same state at both ends (a hold; a cusp passes zero speed in an instant).

    Examples
    --------
    >>> t = [0.0, 1.0, 1.0, 3.0]
    >>> q = [[0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]
    >>> u = [[1, 0], [1, 0], [0, 0], [0, 0]]
    >>> hold_time(t, q, u)
    2.0
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(states, dtype=float)
    u = np.asarray(inputs, dtype=float)
    if t.size < 2:
        return 0.0
    still = np.all(u[:-1] == 0.0, axis=1) & np.all(u[1:] == 0.0, axis=1)
    still &= np.all(q[:-1] == q[1:], axis=1)
    return float(np.sum(np.diff(t)[still]))


def drive_metrics(result: Any, config: Any, patrol: Any, route: Any) -> dict[str, Any]:
    """Drivability numbers of an executed patrol (issue 13), measured on the executed samples.

    Parameters
    ----------
    result : SimulationResult
        The executed run (:func:`coverage_opt.sim.patrol_loop.run_patrol`).
    config : PatrolConfig
    patrol : PatrolPath
        The planned patrol (its ``length`` is the planned length).
    route : RoutePlan
        The planned waypoint states (:func:`coverage_opt.sim.approach.plan_route`).

    Returns
    -------
    dict
        ``waypoint_states``, ``margin`` [m], ``cover_inset`` [m]; ``path_ratio`` (executed
        guide-point length / planned patrol length); ``planned_length`` [m] (the planned
        patrol with its planned manoeuvres: the polyline through the route's waypoints and via
        poses) and ``planned_ratio`` (executed / ``planned_length``); ``planned_arc_length``
        [m] (the planned patrol as planned to be driven: the arc length of the route's planned
        legs, the guide-point curves between the chosen states, from the first waypoint on;
        nothing the closed loop adds) and ``arc_ratio`` (executed / ``planned_arc_length``, the
        honest executed / planned); ``dubins_length`` [m] (the Dubins reference through the
        patrol's waypoints, :func:`coverage_opt.motion.dubins_chain.dubins_chain`: chained
        rear-axle Dubins paths of the minimum turning radius, headings by dynamic programming,
        measured at the guide point) and ``dubins_ratio`` (executed / ``dubins_length``);
        ``peak_steer`` (largest
        ``|phi|``) and ``max_steer`` [rad], ``steer_exceed_fraction`` (samples above ``max_steer``);
        ``peak_steer_rate`` (largest ``|u2|``) and ``max_steer_rate`` [rad/s] (``None``: no
        limit), ``rate_exceed_fraction``; ``infeasible_replans`` (status ``infeasible``) and
        ``unsolved_replans`` (no verified answer, any reason) with their fractions of all
        re-plans (``infeasible_replan_fraction``, ``unsolved_replan_fraction``);
        ``change_replans`` (re-plans the velocity-change trigger called between two sampling
        instants, ``trigger == "change"``); ``holds``
        (fallbacks of :data:`HOLD_KINDS`), ``hold_time_s`` (:func:`hold_time`); ``max_outside``
        (largest distance of the guide point outside ``Omega`` [m], exact) and
        ``outside_fraction`` (samples more than ``margin`` outside); the route's planned
        states: ``route_feasible``, ``route_infeasible_legs``, ``route_vias``, ``route_cusps``,
        ``route_peak_steer``, ``route_peak_steer_rate``, ``route_max_outside``,
        ``route_length`` [m], ``route_seconds`` (time to choose them).
    """
    q = np.asarray(result.states, dtype=float)
    u = np.asarray(result.inputs, dtype=float)
    t = np.asarray(result.t, dtype=float)
    veh = config.vehicle
    xy = q[:, :2]
    keep = np.ones(xy.shape[0], dtype=bool)
    keep[1:] = np.any(np.diff(xy, axis=0) != 0.0, axis=1)
    executed = path_length(xy[keep])
    planned = float(patrol.length)
    n = max(q.shape[0], 1)
    phi = np.abs(q[:, 3])
    u2 = np.abs(u[:, 1])
    rate = veh.max_steer_rate
    replans = list(result.replans)
    infeasible = sum(1 for r in replans if r.get("status") == "infeasible")
    unsolved = sum(1 for r in replans if not r.get("verified"))
    changes = sum(1 for r in replans if r.get("trigger") == "change")
    holds = sum(1 for f in result.fallbacks if f.get("kind") in HOLD_KINDS)
    outside = np.asarray(config.region.distance(xy), dtype=float)
    states = route.states
    summary = states.summary()
    # the planned patrol with every planned manoeuvre: the polyline through the route's driven
    # points (waypoints and via poses) from the first waypoint on, as the patrol's own length
    # is the polyline through its waypoints (straight chords: nothing the car does not plan)
    driven = np.asarray(states.points, dtype=float)
    wp_rows = np.flatnonzero(np.asarray(states.waypoint) >= 0)
    with_vias = path_length(driven[int(wp_rows[0]) :]) if wp_rows.size else planned
    # the planned patrol as the car means to drive it: the arc length of the route's planned
    # legs (the alpha* guide-point curves between the chosen states, at nominal speed), from the
    # first waypoint on; re-plans and connections the closed loop adds are not in it
    leg_len = np.asarray(states.legs.length, dtype=float)
    arc = float(leg_len[int(wp_rows[0]) :].sum()) if wp_rows.size else planned
    gears = np.asarray(states.gears)
    # the curvature-bounded reference through the same waypoints (OMPL-style Dubins chain of
    # the rear axle, guide-point length): how much of the executed length the geometry demands
    poses = np.asarray(patrol.poses, dtype=float)
    ref = dubins_chain(poses[:, :2], patrol.gears, veh.min_turning_radius, veh.wheelbase)
    return {
        "waypoint_states": config.waypoint_states,
        "margin": config.margin,
        "cover_inset": config.inset,
        "path_ratio": executed / planned if planned > 0 else None,
        "planned_length": with_vias,
        "planned_ratio": executed / with_vias if with_vias > 0 else None,
        "planned_arc_length": arc,
        "arc_ratio": executed / arc if arc > 0 else None,
        "dubins_length": ref.length,
        "dubins_ratio": executed / ref.length if ref.length > 0 else None,
        "peak_steer": float(phi.max()) if phi.size else 0.0,
        "max_steer": veh.max_steer,
        "steer_exceed_fraction": float(np.count_nonzero(phi > veh.max_steer * (1 + 1e-9))) / n,
        "peak_steer_rate": float(u2.max()) if u2.size else 0.0,
        "max_steer_rate": rate,
        "rate_exceed_fraction": None
        if rate is None
        else float(np.count_nonzero(u2 > rate * (1 + 1e-9))) / n,
        "infeasible_replans": infeasible,
        "infeasible_replan_fraction": infeasible / len(replans) if replans else 0.0,
        "unsolved_replans": unsolved,
        "unsolved_replan_fraction": unsolved / len(replans) if replans else 0.0,
        "change_replans": changes,
        "holds": holds,
        "hold_time_s": hold_time(t, q, u),
        "max_outside": float(outside.max()) if outside.size else 0.0,
        "outside_fraction": float(np.count_nonzero(outside > config.margin + 1e-9)) / n,
        "route_feasible": bool(summary["feasible"]),
        "route_infeasible_legs": int(summary["infeasible_legs"]),
        "route_vias": int(summary["vias"]),
        "route_cusps": int(np.count_nonzero(np.diff(gears) != 0)) if gears.size > 1 else 0,
        "route_peak_steer": float(summary["peak_steer"]),
        "route_peak_steer_rate": float(summary["peak_steer_rate"]),
        "route_max_outside": float(summary["max_outside"]),
        "route_length": float(summary["length"]),
        "route_seconds": float(summary["seconds"]),
    }
