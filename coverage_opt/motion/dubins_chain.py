"""The Dubins reference of a route: the shortest curvature-bounded path through its waypoints.

How close is the executed patrol to the best a car with this turning radius could do through the
*same* waypoints? The polyline through the disk centres (the patrol's ``length``) is a lower
bound that no car reaches at corners; the reference here is the usual yardstick of planners
such as OMPL (``DubinsStateSpace``): chain Dubins paths (Dubins 1957; words as in
:mod:`coverage_opt.motion.dubins`) of the **rear axle**, the point whose curvature the steering
sets (``|kappa| <= tan(max_steer) / l = 1 / r_min``), through the rear-axle points of the
waypoints, and choose every waypoint's heading by dynamic programming over a grid of
``headings`` values (default 72: 5 degrees). The guide point sits ``l/2`` ahead of the rear
axle; on an arc of radius ``r`` it runs on radius ``sqrt(r^2 + (l/2)^2)``, so the reference is
measured like the executed path, as the **guide-point** length
``r (straight + sqrt(1 + (l / 2r)^2) arcs)``, and the dynamic programme minimises that.

What it is not: a bound for every admissible motion. Dubins paths have curvature jumps (a car
with a finite steering rate needs distance, or a slower speed, to change its curvature), the
headings are on a grid, and cusps other than at the route's own gear changes (Reeds--Shepp
paths) are not considered. It is a reference, measured the same way as the executed path;
``executed / reference`` says how much of the executed length is the planner's and how much the
waypoints' geometry.

A reverse leg (``gear = -1``) is a forward Dubins path of the rear axle with the heading turned
by ``pi`` (the rear axle runs the same curve backwards); the route's own cusps are at waypoints,
where the heading is shared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.dubins import WORD_TURNS, dubins_words
from coverage_opt.types import FloatArray
from coverage_opt.validate import finite_array, integer_at_least, nonnegative, positive

__all__ = ["DubinsChain", "dubins_chain", "DEFAULT_HEADINGS", "MAX_HEADINGS"]

DEFAULT_HEADINGS = 72
"""Heading grid of the dynamic programme (5 degrees)."""

MAX_HEADINGS = 720
"""Largest heading grid (the work per leg is ``headings^2``)."""

_BLOCK = 100_000  # candidate pairs per vectorised call (~ 20 arrays of 6 x 3 floats each)


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class DubinsChain:
    """The Dubins reference of a route (:func:`dubins_chain`).

    Attributes
    ----------
    length : float
        Guide-point length of the chained rear-axle Dubins paths [m].
    rear_length : float
        Their rear-axle length [m] (OMPL's Dubins distance summed along the route).
    theta : numpy.ndarray, shape (M,)
        The chosen heading of every waypoint [rad] (on the grid).
    radius : float
        Turning radius of the rear axle [m].
    headings : int
        Size of the heading grid.
    """

    length: float
    rear_length: float
    theta: FloatArray
    radius: float
    headings: int


def dubins_chain(
    points: ArrayLike,
    gears: ArrayLike | None,
    radius: float,
    wheelbase: float,
    *,
    headings: int = DEFAULT_HEADINGS,
) -> DubinsChain:
    """The Dubins reference through ``points`` in order (see the module docstring).

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Guide-point waypoints in driving order [m] (``M >= 1``).
    gears : array_like, shape (M - 1,), optional
        ``+1`` forward, ``-1`` reverse per leg (default: all forward).
    radius : float
        Minimum turning radius of the rear axle [m] (``Vehicle.min_turning_radius``).
    wheelbase : float
        ``l`` [m]: the guide point is ``l/2`` ahead of the rear axle (0: the rear axle itself).
    headings : int
        Heading grid of the dynamic programme (``8 <= headings <= MAX_HEADINGS``).

    Returns
    -------
    DubinsChain

    Raises
    ------
    InvalidParameterError
        Bad shapes or values (what was expected and what was given).

    Examples
    --------
    A straight route is its own reference; a corner costs more than the polyline.

    >>> round(dubins_chain([[0, 0], [5, 0], [10, 0]], None, 1.0, 0.0).length, 6)
    10.0
    >>> c = dubins_chain([[0, 0], [5, 0], [5, 5]], None, 1.0, 0.0)
    >>> 10.0 < c.length < 11.0  # through the corner: longer than the 10 m polyline
    True
    """
    p = finite_array(points, "points", last=2)
    if p.ndim != 2 or p.shape[0] < 1:
        raise InvalidParameterError(f"points must have shape (M, 2) with M >= 1, got {p.shape}")
    m = p.shape[0]
    if gears is None:
        g = np.ones(max(m - 1, 0))
    else:
        g = np.asarray(gears, dtype=float).reshape(-1)
        if g.size != m - 1 or not np.all(np.isin(g, (-1.0, 1.0))):
            raise InvalidParameterError(
                f"gears must hold one +1 (forward) or -1 (reverse) per leg ({m - 1}), got "
                f"{g.size} values {np.unique(g).tolist() if g.size <= 1000 else '...'}"
            )
    r = positive(radius, "radius", unit="m")
    half = 0.5 * nonnegative(wheelbase, "wheelbase", unit="m")
    n = integer_at_least(headings, "headings", 8)
    if n > MAX_HEADINGS:
        raise InvalidParameterError(f"headings must be at most {MAX_HEADINGS}, got {n}")
    grid = np.linspace(-math.pi, math.pi, n, endpoint=False)
    if m == 1:
        return DubinsChain(0.0, 0.0, np.zeros(1), r, n)
    weight = np.where(WORD_TURNS, math.sqrt(1.0 + (half / r) ** 2), 1.0)  # guide-point arcs
    offset = half * np.stack([np.cos(grid), np.sin(grid)], -1)  # (n, 2): guide - rear
    flip = np.where(g < 0, math.pi, 0.0)  # reverse legs: the rear axle runs forwards, turned

    def words(a: FloatArray, ta: FloatArray, b: FloatArray, tb: FloatArray) -> FloatArray:
        """Segment lengths of every word between rear-axle poses (broadcast) [x r]."""
        return dubins_words(np.concatenate([a, ta[..., None]], -1),
                            np.concatenate([b, tb[..., None]], -1), r)[0]

    cost = np.zeros(n)
    back = np.empty((m - 1, n), dtype=np.int64)
    legs_per_call = max(1, _BLOCK // (n * n))
    for lo in range(0, m - 1, legs_per_call):
        hi = min(m - 1, lo + legs_per_call)
        heading = grid[None, :] + flip[lo:hi, None]  # (k, n)
        seg = words(  # (k, n, n, 6, 3): start heading on axis 1, goal heading on axis 2
            (p[lo:hi, None, :] - offset)[:, :, None], heading[:, :, None],
            (p[lo + 1 : hi + 1, None, :] - offset)[:, None], heading[:, None, :],
        )
        best = np.min(np.sum(seg * weight, axis=-1), axis=-1) * r  # inf for missing words
        for j in range(hi - lo):
            total = cost[:, None] + best[j]
            back[lo + j] = np.argmin(total, axis=0)
            cost = total[back[lo + j], np.arange(n)]
    idx = np.empty(m, dtype=np.int64)
    idx[-1] = int(np.argmin(cost))
    for i in range(m - 2, -1, -1):
        idx[i] = back[i, idx[i + 1]]
    # the rear-axle length of the chosen words, for the chosen headings only
    seg = words(p[:-1] - offset[idx[:-1]], grid[idx[:-1]] + flip,
                p[1:] - offset[idx[1:]], grid[idx[1:]] + flip)  # (m - 1, 6, 3)
    word = np.argmin(np.sum(seg * weight, axis=-1), axis=-1)
    rear = float(np.sum(np.take_along_axis(seg.sum(-1), word[:, None], -1)) * r)
    theta = grid[idx]
    theta.flags.writeable = False
    return DubinsChain(float(cost[idx[-1]]), rear, theta, r, n)
