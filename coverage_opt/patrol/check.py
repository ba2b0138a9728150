"""The independent check of a patrol path (:func:`check_patrol`).

The check uses neither the planner's neighbour graph nor its walk or heading code: at run time
it imports only the angle wrapping of :mod:`~coverage_opt.patrol.common` (and
:class:`~coverage_opt.patrol.path.PatrolPath` for annotations only), and verifies a path from
its cover, route, poses and gears alone.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.patrol.common import wrap_arr
from coverage_opt.types import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from coverage_opt.patrol.path import PatrolPath

__all__ = ["check_patrol"]


def _gear_flip(gears: ArrayLike) -> FloatArray:
    """Heading offset of each leg's driving direction: 0 forward, pi reverse [rad]."""
    return np.where(np.asarray(gears) < 0, np.pi, 0.0)


def check_patrol(path: PatrolPath, *, tol: float = 1e-9) -> tuple[str, ...]:
    """Check a patrol path independently of the planner; return the problems found.

    The check does not use the planner's neighbour graph. It verifies: every waypoint sits on
    its centre and lies in the region (or on its boundary); every leg lies in the region; every
    leg joins two distinct centres and is driven with ``|theta - leg heading direction| < pi/2``
    at both ends (the chained-form condition in a frame along the leg; also in the rear-axle
    frame when the path was built for a wheelbase); ``order`` lists the first
    visits of ``route``; ``closed`` paths end at their first pose; ``visited_fraction`` and
    ``length`` match the route.

    Parameters
    ----------
    path : PatrolPath
        The path to check.
    tol : float, optional
        Geometric tolerance relative to ``R_c``.

    Returns
    -------
    tuple of str
        One message per problem; empty when the path passes.
    """
    import shapely

    problems: list[str] = []
    cover = path.cover
    c = np.asarray(cover.centers, dtype=float)
    poly = cover.region.polygon
    eps_len = tol * float(cover.radius) + 1e-12 * float(np.max(np.abs(c)))
    route = np.asarray(path.route)
    poses = np.asarray(path.poses)
    if poses.shape != (route.size, 3):
        problems.append(f"poses has shape {poses.shape}, expected ({route.size}, 3)")
        return tuple(problems)
    off = np.hypot(*(poses[:, :2] - c[route]).T)
    if np.any(off > eps_len):
        problems.append(f"{int(np.sum(off > eps_len))} waypoints are not on their centres")
    # distance to the region, computed only where a waypoint is not strictly inside (0 there):
    # contains_xy tests the coordinates without building 10^5 point geometries
    shapely.prepare(poly)
    outside = np.zeros(route.size)
    strictly_inside = shapely.contains_xy(poly, poses[:, 0], poses[:, 1])
    if not np.all(strictly_inside):
        rest = ~strictly_inside
        outside[rest] = shapely.distance(poly, shapely.points(poses[rest, :2]))
    if np.any(outside > eps_len):
        problems.append(f"{int(np.sum(outside > eps_len))} waypoints lie outside the region")
    if route.size > 1:
        segs = shapely.linestrings(np.stack([poses[:-1, :2], poses[1:, :2]], axis=1))
        shapely.prepare(poly)
        inside = shapely.covers(poly, segs)
        if not np.all(inside):
            spill = shapely.length(shapely.difference(segs[~inside], poly))
            if np.any(spill > eps_len):
                problems.append(f"{int(np.sum(spill > eps_len))} legs leave the region")
        d = np.diff(poses[:, :2], axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        if np.any(length <= eps_len):
            problems.append(f"{int(np.sum(length <= eps_len))} legs have zero length")
        gears = np.asarray(path.gears)
        phi = np.arctan2(d[:, 1], d[:, 0]) + np.where(gears < 0, np.pi, 0.0)
        worst = np.maximum(
            np.abs(wrap_arr(poses[:-1, 2] - phi)), np.abs(wrap_arr(poses[1:, 2] - phi))
        )
        if np.any(worst >= math.pi / 2):
            problems.append(
                f"{int(np.sum(worst >= math.pi / 2))} legs have a heading pi/2 or more off the "
                "leg direction at an end"
            )
        if path.wheelbase > 0:
            half = 0.5 * path.wheelbase
            h0, h1 = poses[:-1, 2] + _gear_flip(gears), poses[1:, 2] + _gear_flip(gears)
            ra = poses[:-1, :2] - half * np.column_stack([np.cos(h0), np.sin(h0)])
            rb = poses[1:, :2] - half * np.column_stack([np.cos(h1), np.sin(h1)])
            dr = rb - ra
            psi = np.arctan2(dr[:, 1], dr[:, 0])
            rear = np.maximum(np.abs(wrap_arr(h0 - psi)), np.abs(wrap_arr(h1 - psi)))
            short = np.hypot(dr[:, 0], dr[:, 1]) <= eps_len
            if np.any((rear >= math.pi / 2) | short):
                problems.append(
                    f"{int(np.sum((rear >= math.pi / 2) | short))} legs are not joinable in their "
                    f"rear-axle frames (wheelbase {path.wheelbase} m)"
                )
        if abs(float(length.sum()) - path.length) > 1e-9 * max(1.0, path.length):
            problems.append(f"length {path.length} differs from the sum of legs {length.sum()}")
    _, first = np.unique(route, return_index=True)
    expect = route[np.sort(first)]
    if not np.array_equal(expect, np.asarray(path.order)):
        problems.append("order is not the sequence of first visits of route")
    if path.closed and (route[0] != route[-1] or not np.allclose(poses[0], poses[-1])):
        problems.append("closed path does not end at its first pose")
    n = c.shape[0]
    if abs(path.visited_fraction - np.unique(route).size / n) > 1e-12:
        problems.append("visited_fraction does not match the route")
    return tuple(problems)
