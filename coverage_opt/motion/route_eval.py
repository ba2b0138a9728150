"""Legs between full waypoint states, evaluated in bulk: the numbers the route search reads.

A leg between two boundary states ``(x, y, theta, phi)`` is the polynomial family's
closed-form optimal member ``alpha*`` of the planner's performance index (what a solver picks
in free space), with the trajectory stage's formulas: the leg frame at the rear axles
(:class:`~coverage_opt.motion.frame.LegFrame`), the quintic Hermite base ``F0`` of
:meth:`~coverage_opt.motion.chained.PolynomialFamily.from_boundary`, ``alpha*`` of
:meth:`~coverage_opt.motion.chained.PolynomialFamily.optimal_alpha` (linear in ``F0``'s
coefficients: one dot product per leg), the nominal-speed time law of the patrol loop (duration =
guide-point path length / speed, ``v1 = D / T``, as :func:`coverage_opt.sim.legs.leg_duration`)
and the maps (14)/(15): at sampled abscissae the steering angle ``phi``, the steering rate
``u2``, the heading relative to the leg axis and the guide point. A reverse leg is the mirrored
car's forward leg (heading ``theta + pi``, steering ``-phi``, same rear axle; see
:func:`coverage_opt.sim.legs.mirror_states`); the guide point checked against ``Omega`` is the
real one. The tests hold these numbers equal to :func:`~coverage_opt.motion.leg.plan_leg`'s.

:func:`evaluate_legs` does this for any number of legs at once (numpy broadcasting; the search
of :mod:`coverage_opt.motion.route` evaluates every candidate pair of a leg in one call);
:func:`check_legs` checks a route's chosen states densely against the full limits and the exact
distance to ``Omega``. :class:`RouteContext` holds what stays fixed over a route: the vehicle's
limits, the index, ``Omega`` with its signed-distance grid (:class:`DistanceGrid`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.chained import INDEX_ORDER, PolynomialFamily
from coverage_opt.motion.timing import RATE_FRACTION, rate_slowdown
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.types import FloatArray
from coverage_opt.validate import finite_array, integer_at_least, nonnegative, positive

__all__ = [
    "CHART_GUARD",
    "CHECK_STEP",
    "CHECK_MAX_SAMPLES",
    "CHORD_FACTOR",
    "DistanceGrid",
    "signed_distance",
    "RouteContext",
    "LegChecks",
    "evaluate_legs",
    "check_legs",
    "lobatto",
    "leg_basis",
]

CHECK_STEP = 0.002
"""Largest guide-point spacing [m] of :func:`check_legs`' second pass (bound slack <= 1 mm)."""

CHECK_MAX_SAMPLES = 32_769
"""Most samples of one leg in :func:`check_legs` (legs over 65 m are sampled coarser)."""

CHORD_FACTOR = 1.01
"""Largest guide-point path between two samples over their chord in :func:`check_legs`' bound
(a leg within the steering limit turns by less than 0.3 rad between samples 0.2 m apart: at
most 0.4 % longer than the chord)."""

CHART_GUARD = math.radians(80.0)
"""Largest heading relative to the leg axis along a leg [rad] (the trajectory problem's
default chart guard, ``coverage_opt.trajectory.problem.DEFAULT_MAX_HEADING``)."""

_TWO_PI = 2.0 * math.pi
_DIRECTION = np.array([0.0, 0.0, 0.0, -1.0, 3.0, -3.0, 1.0])
_DIRECTION.flags.writeable = False


def wrap(a: ArrayLike) -> FloatArray:
    """Angles wrapped to ``[-pi, pi)`` [rad]."""
    return np.remainder(np.asarray(a, dtype=float) + math.pi, _TWO_PI) - math.pi


def signed_distance(region: Any, points: ArrayLike) -> FloatArray:
    """Signed distance [m] of ``points`` (k, 2) to ``∂Omega``: positive inside ``Omega``,
    negative outside (``region.distance_to_boundary`` signed by ``region.contains``)."""
    pts = np.asarray(points, dtype=float)
    d = np.asarray(region.distance_to_boundary(pts), dtype=float)
    return np.where(np.asarray(region.contains(pts), dtype=bool), d, -d)


def _alpha_weights(index: str) -> FloatArray:
    """``w`` with ``alpha* = base @ w`` for the family's index (base coefficients in ``s``).

    ``alpha* = -q1 / (2 q2)`` is linear in the base coefficients and independent of ``D``
    (both ``q`` scale alike), so the weights are the optima of the unit bases, computed by
    :meth:`PolynomialFamily.optimal_alpha` itself.
    """
    w = np.zeros(7)
    for k in range(6):
        base = np.zeros(7)
        base[k] = 1.0
        w[k] = PolynomialFamily(x0=0.0, xf=1.0, base=base).optimal_alpha(index)  # type: ignore[arg-type]
    w.flags.writeable = False
    return w


def lobatto(n: int) -> FloatArray:
    """``n`` Chebyshev-Lobatto abscissae in ``[0, 1]`` (ends included, denser near the ends,
    where a leg's steering and steering rate peak).

    Examples
    --------
    >>> lobatto(3).round(12).tolist()
    [0.0, 0.5, 1.0]
    """
    k = np.arange(n)
    s = 0.5 * (1.0 - np.cos(np.pi * k / (n - 1)))
    s[0], s[-1] = 0.0, 1.0
    return s


def leg_basis(s: FloatArray) -> FloatArray:
    """``V[i, k * n + j] = d^k/ds^k s^i`` at ``s_j`` for ``k = 0..3``: shape ``(7, 4 n)``."""
    n = s.size
    v = np.zeros((7, 4 * n))
    for k in range(4):
        for i in range(k, 7):
            v[i, k * n : (k + 1) * n] = math.perm(i, k) * s ** (i - k)
    v.flags.writeable = False
    return v


# ====================================================================== region distances
class DistanceGrid:
    """Signed distance to ``∂Omega`` on a grid (positive inside), bilinear between nodes.

    Node values are exact (``region.distance_to_boundary``, signed by ``region.contains``).
    The distance is 1-Lipschitz, so the bilinear interpolant is within ``h / sqrt(2)`` of the
    true value for a grid step ``h`` (:attr:`tolerance`). Points off the grid count as far
    outside (``-inf``).

    Parameters
    ----------
    region : Region-like
        ``bounds``, ``distance_to_boundary(points)`` and ``contains(points)``.
    step : float
        Wanted grid step [m]; raised so that the grid has at most ``max_nodes`` nodes.
    pad : float
        Border around the region's bounds [m].
    max_nodes : int
        Largest number of grid nodes.
    """

    def __init__(self, region: Any, step: float, pad: float, max_nodes: int = 2_000_000) -> None:
        x0, y0, x1, y1 = (float(v) for v in region.bounds)
        x0, y0, x1, y1 = x0 - pad, y0 - pad, x1 + pad, y1 + pad
        h = max(float(step), math.sqrt((x1 - x0) * (y1 - y0) / max_nodes))
        nx = int(math.ceil((x1 - x0) / h)) + 1
        ny = int(math.ceil((y1 - y0) / h)) + 1
        gx, gy = np.meshgrid(x0 + h * np.arange(nx), y0 + h * np.arange(ny), indexing="ij")
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        self.values = signed_distance(region, pts).reshape(nx, ny)
        self.flat = self.values.ravel()
        self.origin = (x0, y0)
        self.step = h
        self.shape = (nx, ny)
        self.tolerance = h / math.sqrt(2.0)

    def __call__(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Interpolated signed distance at the points ``(x, y)`` [m] (equal shapes)."""
        h = self.step
        u = (np.asarray(x, dtype=float) - self.origin[0]) / h
        v = (np.asarray(y, dtype=float) - self.origin[1]) / h
        nx, ny = self.shape
        off = (u < 0.0) | (v < 0.0) | (u > nx - 1) | (v > ny - 1)
        i = np.clip(u.astype(np.int64), 0, nx - 2)
        j = np.clip(v.astype(np.int64), 0, ny - 2)
        fu = np.clip(u - i, 0.0, 1.0)
        fv = np.clip(v - j, 0.0, 1.0)
        k = i * ny + j
        g = self.flat
        a = g[k] + fu * (g[k + ny] - g[k])
        b = g[k + 1] + fu * (g[k + ny + 1] - g[k + 1])
        return np.where(off, -np.inf, a + fv * (b - a))


# ====================================================================== the fixed setting
class RouteContext:
    """What stays fixed while the states of a route are chosen and checked.

    Parameters
    ----------
    vehicle : Vehicle
        ``wheelbase``, ``max_steer``, ``max_steer_rate`` (``None``: no rate limit) and the
        nominal ``speed`` of the time law.
    region : Region-like, optional
        ``Omega``: ``bounds``, ``distance_to_boundary``, ``contains`` and ``distance``
        (:class:`~coverage_opt.cover.region.Region`); ``None``: no region constraint.
    margin : float
        Allowed distance of the guide point outside ``Omega`` [m] (default 0).
    inset : float
        Distance [m] the guide point must keep inside ``Omega`` (default 0): the legs are
        judged against ``Omega`` shrunk by ``inset`` (the search's grid, the dense check's
        exact signed distance), e.g. to leave the closed loop some slack (:meth:`with_inset`).
    index : {"length", "curvature"}
        The planner's performance index: each leg is its ``alpha*`` member.
    reserve : float
        Fraction of the steering and steering-rate limits the search keeps in reserve for what
        the closed loop adds (re-plans from integrated states, sampling), in ``[0, 1)``;
        :func:`check_legs` uses the full limits.
    samples : int
        Samples per leg in the search (Chebyshev-Lobatto abscissae, :func:`lobatto`).
    grid_step : float, optional
        Step of the signed-distance grid [m] (default ``l / 10``, at least 0.02 m; coarser
        for very large regions, see :class:`DistanceGrid`).
    cc_vias : bool
        Let the route's repair of infeasible legs try via poses on continuous-curvature paths
        (:mod:`coverage_opt.motion.cc_turns`) before Dubins paths (default False;
        ``[patrol] via_paths = "cc"``).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        *,
        region: Any = None,
        margin: float = 0.0,
        inset: float = 0.0,
        index: str = "curvature",
        reserve: float = 0.1,
        samples: int = 13,
        grid_step: float | None = None,
        cc_vias: bool = False,
    ) -> None:
        if not isinstance(vehicle, Vehicle):
            raise InvalidParameterError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
        if index not in INDEX_ORDER:
            raise InvalidParameterError(
                f"index must be one of {sorted(INDEX_ORDER)}, got {index!r}"
            )
        reserve = float(reserve)
        if not (math.isfinite(reserve) and 0.0 <= reserve < 1.0):
            raise InvalidParameterError(f"reserve must lie in [0, 1), got {reserve!r}")
        self.vehicle = vehicle
        self.region = region
        self.margin = nonnegative(margin, "margin", unit="m")
        self.inset = nonnegative(inset, "inset", unit="m")
        self.index = index
        self.reserve = reserve
        self.cc_vias = bool(cc_vias)
        self.samples = integer_at_least(samples, "samples", 3)
        self.s = lobatto(self.samples)
        self.basis = leg_basis(self.s)
        self.weights = _alpha_weights(index)
        keep = 1.0 - reserve
        self.steer_limit = keep * vehicle.max_steer
        rate = vehicle.max_steer_rate
        self.rate_limit = math.inf if rate is None else keep * float(rate)
        self.grid: DistanceGrid | None = None
        if region is not None:
            l = vehicle.wheelbase  # noqa: E741 - the paper's symbol
            step = max(0.02, l / 10.0) if grid_step is None else positive(grid_step, "grid_step")
            self.grid = DistanceGrid(region, step, pad=4.0 * l + 2.0)

    def with_inset(self, inset: float) -> RouteContext:
        """The same context (limits, index, region, the same distance grid) with another
        :attr:`inset` [m]."""
        other = copy.copy(self)
        other.inset = nonnegative(inset, "inset", unit="m")
        return other

    def outside(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Conservative distance outside ``Omega`` shrunk by :attr:`inset` [m] from the grid:
        ``max(0, tol + inset - sd)``."""
        assert self.grid is not None
        return np.maximum(self.grid.tolerance + self.inset - self.grid(x, y), 0.0)

    def segment_clearance(self, pa: FloatArray, pb: FloatArray) -> FloatArray:
        """Distance [m] from each segment ``pa[k] pb[k]`` to ``∂Omega`` if it lies inside
        ``Omega``, else 0 (no region: ``inf``); legs whose guide points stay that close to the
        segment need no inside test."""
        n = pa.shape[0]
        if self.region is None:
            return np.full(n, np.inf)
        import shapely

        poly = getattr(self.region, "polygon", self.region)
        lines = shapely.linestrings(np.stack([pa, pb], axis=1))
        inside = shapely.contains(poly, lines) if n else np.zeros(0, bool)
        d = shapely.distance(poly.boundary, lines) if n else np.zeros(0)
        return np.where(inside, np.maximum(d - self.inset, 0.0), 0.0)


# ====================================================================== evaluation
def evaluate_legs(
    ctx: RouteContext,
    pa: FloatArray,
    ta: FloatArray,
    fa: FloatArray,
    pb: FloatArray,
    tb: FloatArray,
    fb: FloatArray,
    rev: FloatArray,
    *,
    s: FloatArray | None = None,
    basis: FloatArray | None = None,
    outside: Callable[[FloatArray, FloatArray], FloatArray] | None = None,
    clearance: FloatArray | None = None,
    steer_limit: float | None = None,
    rate_limit: float | None = None,
) -> dict[str, FloatArray]:
    """Legs from ``(pa, ta, fa)`` to ``(pb, tb, fb)``; every argument broadcasts to ``S``.

    Parameters
    ----------
    ctx : RouteContext
    pa, pb : numpy.ndarray, shape (..., 2)
        Guide points of the leg ends [m] (``S + (2,)`` after broadcasting).
    ta, tb, fa, fb : numpy.ndarray
        Real headings and steering angles at the ends [rad].
    rev : numpy.ndarray
        1.0 for a reverse leg, 0.0 forward.
    s, basis : numpy.ndarray, optional
        Sample abscissae in ``[0, 1]`` and their :func:`leg_basis`; default the context's.
    outside : callable, optional
        ``outside(x, y)``: distance of world points outside ``Omega`` [m] (default: the
        context's grid, if it has a region; pass ``None`` with a region-less context).
    clearance : numpy.ndarray, optional
        Per leg (broadcast to ``S``): the segment's clearance (:meth:`RouteContext.
        segment_clearance`); legs whose guide points provably stay inside skip the test.
    steer_limit, rate_limit : float, optional
        Limits of the ``violation`` [rad], [rad/s]; default the context's (with reserve).

    Returns
    -------
    dict of numpy.ndarray, shape ``S``
        ``cost`` (bending energy ``integral kappa^2 ds`` of the rear-axle path [1/m]),
        ``steer`` (peak ``|phi|`` [rad]), ``rate`` (peak ``|u2|`` at nominal speed [rad/s]),
        ``heading`` (peak heading from the leg axis, ends included [rad]), ``outside`` [m],
        ``duration`` [s], ``length`` (guide-point path [m]), ``alpha`` [m] and ``violation``
        (normalised sum of the excesses over the limits; 0 when every limit holds).
    """
    veh = ctx.vehicle
    l = veh.wheelbase  # noqa: E741 - the paper's symbol
    half = 0.5 * l
    if s is None:
        s, basis = ctx.s, ctx.basis
    assert basis is not None
    if outside is None and ctx.grid is not None:
        outside = ctx.outside
    steer_lim = ctx.steer_limit if steer_limit is None else steer_limit
    rate_lim = ctx.rate_limit if rate_limit is None else rate_limit
    rax = pa[..., 0] - half * np.cos(ta)
    ray = pa[..., 1] - half * np.sin(ta)
    rbx = pb[..., 0] - half * np.cos(tb)
    rby = pb[..., 1] - half * np.sin(tb)
    dx, dy = rbx - rax, rby - ray
    shape = np.broadcast_shapes(dx.shape, np.shape(fa), np.shape(fb), np.shape(rev))
    dx, dy = np.broadcast_to(dx, shape), np.broadcast_to(dy, shape)
    d = np.hypot(dx, dy)
    d_safe = np.maximum(d, 1e-9)
    psi = np.arctan2(dy, dx)
    flip = np.pi * rev
    sign = np.broadcast_to(1.0 - 2.0 * rev, shape)
    la = wrap(ta + flip - psi)
    lb = wrap(tb + flip - psi)
    end_heading = np.maximum(np.abs(la), np.abs(lb))
    # ends outside the chart: evaluated at the guard (the violation rejects the leg anyway)
    g = CHART_GUARD
    ta_c, tb_c = np.tan(np.clip(la, -g, g)), np.tan(np.clip(lb, -g, g))
    ca3 = (1.0 + ta_c * ta_c) ** 1.5  # 1 / cos^3
    cb3 = (1.0 + tb_c * tb_c) ** 1.5
    d0 = d_safe * ta_c
    d1 = d_safe * tb_c
    e0 = d_safe * d_safe * np.tan(sign * fa) * ca3 / l
    e1 = d_safe * d_safe * np.tan(sign * fb) * cb3 / l
    # F0 of PolynomialFamily.from_boundary with y0 = yf = 0 (the frame's x axis joins the rears),
    # coefficient-major (7, N): the samples run along the first axis (fast reductions)
    nn = d.size
    coef = np.zeros((7, nn))
    coef[1] = d0.reshape(-1)
    coef[2] = 0.5 * e0.reshape(-1)
    coef[3] = (-6.0 * d0 - 4.0 * d1 - 1.5 * e0 + 0.5 * e1).reshape(-1)
    coef[4] = (8.0 * d0 + 7.0 * d1 + 1.5 * e0 - e1).reshape(-1)
    coef[5] = (-3.0 * d0 - 3.0 * d1 - 0.5 * e0 + 0.5 * e1).reshape(-1)
    alpha = ctx.weights @ coef
    coef += _DIRECTION[:, None] * alpha
    n = s.size
    flat = basis.T @ coef  # (4 n, N): F, F_s, F_ss, F_sss at the samples
    p0, p1, p2, p3 = (flat[k * n : (k + 1) * n] for k in range(4))
    dflat = d_safe.reshape(-1)
    inv = 1.0 / dflat
    f1 = p1 * inv
    f2 = p2 * (inv * inv)
    f3 = p3 * (inv * inv * inv)
    q = 1.0 + f1 * f1
    r = np.sqrt(q)
    c3 = 1.0 / (q * r)  # cos^3(theta)
    t = (l * f2) * c3  # tan(phi)
    t2 = t * t
    cth = 1.0 / r
    sc = s[:, None]
    gx = dflat * sc + half * cth  # guide point of the (mirrored) car
    gy = p0 + half * (f1 * cth)
    ddx, ddy = np.diff(gx, axis=0), np.diff(gy, axis=0)
    length = np.maximum(np.sqrt(ddx * ddx + ddy * ddy).sum(axis=0), 1e-9)
    duration = length / veh.speed
    v1 = dflat / duration
    u2 = (l * c3 * f3 - 3.0 * f1 * r * t2 / l) * (v1 / (1.0 + t2))
    trap = np.diff(s)
    wts = np.zeros(n)
    wts[:-1] += 0.5 * trap
    wts[1:] += 0.5 * trap
    cost = (wts @ (t2 * r)) * dflat / (l * l)
    steer = np.arctan(np.max(np.abs(t), axis=0))
    rate = np.max(np.abs(u2), axis=0)
    # the time law's slow-down (motion/timing.py): u2 is proportional to v1, so a leg over the
    # rate at nominal speed is driven slower by the factor that brings it to RATE_FRACTION of
    # the limit; its path (and steering angle) is the same
    if veh.max_steer_rate is not None and math.isfinite(veh.max_steer_rate):
        # slowed to the executor's fraction, or just inside this evaluation's limit if lower
        frac = RATE_FRACTION
        if RATE_FRACTION * veh.max_steer_rate >= rate_lim:
            frac = rate_lim / veh.max_steer_rate * (1.0 - 1e-9)
        slow = rate_slowdown(rate, veh.max_steer_rate, frac)
    else:
        slow = np.ones_like(rate)
    rate = rate / slow
    duration = duration * slow
    heading = np.maximum(np.arctan(np.max(np.abs(f1), axis=0)), end_heading.reshape(-1))
    out = np.zeros(nn)
    if outside is not None:
        need = np.ones(nn, dtype=bool)
        if clearance is not None:
            bound = np.max(np.abs(p0), axis=0) + l + 1e-9
            clr = np.broadcast_to(clearance, shape).reshape(-1)
            need = bound >= clr - ctx.margin
        if np.any(need):
            sg = sign.reshape(-1)[need]
            rx = dflat[need] * sc + sg * half * cth[:, need]  # the real guide point
            ry = p0[:, need] + sg * half * (f1[:, need] * cth[:, need])
            c = np.cos(psi).reshape(-1)[need]
            sn = np.sin(psi).reshape(-1)[need]
            wx = np.broadcast_to(rax, shape).reshape(-1)[need] + c * rx - sn * ry
            wy = np.broadcast_to(ray, shape).reshape(-1)[need] + sn * rx + c * ry
            out[need] = np.max(outside(wx, wy), axis=0)
    violation = (
        np.maximum(steer / steer_lim - 1.0, 0.0)
        + (np.maximum(rate / rate_lim - 1.0, 0.0) if math.isfinite(rate_lim) else 0.0)
        + 10.0 * np.maximum(heading / g - 1.0, 0.0)
        + np.maximum(out - ctx.margin, 0.0) / l
        + 10.0 * (d.reshape(-1) <= 1e-9)
    )
    res = {
        "cost": cost,
        "steer": steer,
        "rate": rate,
        "heading": heading,
        "outside": out,
        "duration": duration,
        "length": length,
        "alpha": alpha,
        "violation": violation,
        "slowdown": slow,
    }
    return {k: v.reshape(shape) for k, v in res.items()}


# ====================================================================== dense check
@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class LegChecks:
    """The legs of a route between given waypoint states, checked densely (one entry per leg).

    Attributes
    ----------
    cost : numpy.ndarray, shape (M - 1,)
        Bending energy ``integral kappa^2 ds`` of the rear-axle path [1/m].
    peak_steer, peak_steer_rate : numpy.ndarray
        Largest ``|phi|`` [rad] and ``|u2|`` at nominal speed [rad/s] of the ``alpha*`` member.
    peak_heading : numpy.ndarray
        Largest heading from the leg axis [rad] (the chart needs ``< pi/2``).
    outside : numpy.ndarray
        Largest distance of the guide point outside ``Omega`` [m], a sound bound between the
        samples (:func:`check_legs`; 0 inside, 0 without a region); with a context
        :attr:`~RouteContext.inset`, outside ``Omega`` shrunk by it.
    duration, length : numpy.ndarray
        Leg duration at nominal speed [s] and guide-point path length [m].
    feasible : numpy.ndarray of bool
        Every limit met: ``|phi| <= max_steer``, ``|u2| <= max_steer_rate`` (if set), heading
        within :data:`CHART_GUARD`, ``outside <= margin``.
    """

    cost: FloatArray
    peak_steer: FloatArray
    peak_steer_rate: FloatArray
    peak_heading: FloatArray
    outside: FloatArray
    duration: FloatArray
    length: FloatArray
    feasible: np.ndarray


def as_route(points: ArrayLike, gears: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Checked waypoints ``(M, 2)`` and the reverse flags ``(M - 1,)`` (1.0 = reverse)."""
    p = finite_array(points, "waypoints", last=2)
    if p.ndim != 2 or p.shape[0] < 1:
        raise InvalidParameterError(f"waypoints must have shape (M, 2) with M >= 1, got {p.shape}")
    g = np.asarray(gears, dtype=float).reshape(-1)
    if g.size != p.shape[0] - 1 or not np.all(np.isin(g, (-1.0, 1.0))):
        raise InvalidParameterError(
            f"gears must hold one +1 (forward) or -1 (reverse) per leg ({p.shape[0] - 1}), got "
            f"{np.asarray(gears).tolist()!r}"
        )
    return p, (g < 0).astype(float)


def check_legs(
    ctx: RouteContext,
    points: ArrayLike,
    gears: ArrayLike,
    theta: ArrayLike,
    phi: ArrayLike,
    *,
    samples: int = 101,
) -> LegChecks:
    """Check the legs between given waypoint states densely against the full limits.

    Independent of the search's grid: the distance outside ``Omega`` is exact (the signed
    distance to ``∂Omega``, holes included, at every sample; with an
    :attr:`RouteContext.inset`, outside ``Omega`` shrunk by it) and **sound between the
    samples**: the signed distance is 1-Lipschitz, so a point of the leg between two samples
    ``h`` apart along the guide-point path is at most ``h / 2`` closer to ``∂Omega`` than the
    nearer sample, and ``outside`` is the largest ``inset + h / 2 - sd`` over the samples (0
    when negative; ``h`` is the leg's largest chord between samples times
    :data:`CHORD_FACTOR`). A leg that the bound does not prove inside at ``samples`` samples is
    sampled again every :data:`CHECK_STEP` of its guide-point path (at most
    :data:`CHECK_MAX_SAMPLES` samples: ``h / 2 <= 1`` mm up to 65 m), and all its numbers are
    the finer pass's. Measured: 101 samples on a 20 m leg (0.2 m apart) passed a leg that cuts
    the field-with-pond's hole corner (13, 14) by 19 mm (its sweep-up drove it 6 mm outside).

    Parameters
    ----------
    ctx : RouteContext
    points : array_like, shape (M, 2)
        Waypoint guide points [m].
    gears : array_like, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse per leg.
    theta, phi : array_like, shape (M,)
        Headings and steering angles [rad].
    samples : int
        Samples per leg of the first pass.

    Returns
    -------
    LegChecks
    """
    p, rev = as_route(points, gears)
    th = np.asarray(theta, dtype=float).reshape(-1)
    ph = np.asarray(phi, dtype=float).reshape(-1)
    if th.size != p.shape[0] or ph.size != p.shape[0]:
        raise InvalidParameterError(
            f"theta and phi need one value per waypoint ({p.shape[0]}), got {th.size} and "
            f"{ph.size}"
        )
    if p.shape[0] < 2:
        e = np.zeros(0)
        return LegChecks(e, e, e, e, e, e, e, np.zeros(0, dtype=bool))
    n0 = integer_at_least(samples, "samples", 3)
    region = ctx.region
    inset = ctx.inset

    def bound(x: FloatArray, y: FloatArray) -> FloatArray:
        # x, y: (samples, legs); the Lipschitz bound of the docstring at every sample
        pts = np.column_stack([np.ravel(x), np.ravel(y)])
        sd = signed_distance(region, pts).reshape(np.shape(x))
        chord = np.hypot(np.diff(x, axis=0), np.diff(y, axis=0))
        h = CHORD_FACTOR * np.max(chord, axis=0, initial=0.0)
        return np.maximum(inset + 0.5 * h - sd, 0.0)

    veh = ctx.vehicle
    rate = math.inf if veh.max_steer_rate is None else float(veh.max_steer_rate)

    def run(k: np.ndarray, n: int) -> dict[str, FloatArray]:
        s = np.linspace(0.0, 1.0, n)
        return evaluate_legs(
            ctx, p[:-1][k], th[:-1][k], ph[:-1][k], p[1:][k], th[1:][k], ph[1:][k], rev[k],
            s=s, basis=leg_basis(s), outside=bound if region is not None else None,
            steer_limit=veh.max_steer, rate_limit=rate,
        )

    legs = np.arange(p.shape[0] - 1)
    ev = {key: np.array(v, dtype=float) for key, v in run(legs, n0).items()}
    if region is not None:
        again = legs[(ev["outside"] > ctx.margin) & (ev["length"] / (n0 - 1) > CHECK_STEP)]
        if again.size:
            want = np.ceil(ev["length"][again] / CHECK_STEP).astype(np.int64)
            # sample counts 2^j + 1, so that the legs are evaluated in a few bulk calls
            j = np.ceil(np.log2(np.maximum(want, n0 - 1))).astype(np.int64)
            counts = np.minimum(2**j + 1, CHECK_MAX_SAMPLES)
            for n in np.unique(counts).tolist():
                k = again[counts == n]
                fine = run(k, int(n))
                for key in ev:
                    ev[key][k] = fine[key]
    return LegChecks(
        cost=ev["cost"],
        peak_steer=ev["steer"],
        peak_steer_rate=ev["rate"],
        peak_heading=ev["heading"],
        outside=ev["outside"],
        duration=ev["duration"],
        length=ev["length"],
        feasible=np.asarray(ev["violation"] <= 0.0, dtype=bool),
    )
