"""Continuous-curvature (CC) paths: clothoid-arc-clothoid turns joined by a straight.

A Dubins path (:mod:`coverage_opt.motion.dubins`) jumps from zero curvature to full lock where
an arc meets a straight; a car with a finite steering rate cannot follow that, and via poses cut
from it ask the polynomial legs between them for a curvature step (issue 13). The CC turn of
Fraichard & Scheuer ("From Reeds and Shepp's to continuous-curvature paths", IEEE T-RO 2004)
does not: the curvature ``kappa`` of the rear axle ramps linearly in arc length (a clothoid of
sharpness ``sigma`` [1/m^2]) from 0 to at most ``kappa_max`` [1/m], stays there on an arc, and
ramps back to 0. A turn of deflection ``|delta| < kappa_max^2 / sigma`` has no arc and peaks at
``sqrt(|delta| sigma)``.

:func:`cc_path` joins two rear-axle poses by the CSC family with *signed* deflections (turn,
straight, turn: the four CSC Dubins words in one continuous parametrisation): the unknowns are
the first turn's deflection and the straight's length (the second turn's deflection closes the
heading), solved by Newton's method from each CSC Dubins word of an equivalent radius. The
shortest solution (optionally only among those a predicate accepts, e.g. staying in ``Omega``)
is returned; none if no CSC path exists (very close poses need CCC words, not done here).
:func:`cc_states` cuts a path into states ``(x, y, theta, kappa)`` at the junctions of its
pieces and every ``max_turn`` along arcs: via poses whose curvature is consistent with their
neighbours. :func:`cc_limits` takes ``kappa_max`` and ``sigma`` from a vehicle: ``kappa_max =
tan(phi_max) / l`` and ``sigma = u2_max cos^2(phi_max) / (l v)`` (``d kappa / ds = u2 /
(l v cos^2 phi)`` at speed ``v``), both with a reserve.

Positions are integrated with Gauss-Legendre quadrature on sub-pieces of at most 0.25 rad of
heading change (exact to rounding for these smooth integrands).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.dubins import dubins_paths
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.types import FloatArray, Pose
from coverage_opt.validate import positive

__all__ = [
    "CCLimits",
    "CCPath",
    "cc_limits",
    "cc_turn",
    "cc_turn_from",
    "cc_path",
    "cc_sample",
    "cc_states",
]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
_MAX_DTH = 0.25  # heading change per quadrature sub-piece [rad]
_NEWTON_ITERS = 40
_NEWTON_TOL = 1e-9  # [m]


@dataclass(frozen=True, slots=True)
class CCLimits:
    """Curvature limits of a CC path.

    Attributes
    ----------
    kappa : float
        Largest curvature ``kappa_max`` [1/m].
    sigma : float
        Largest sharpness ``|d kappa / ds|`` [1/m^2].
    """

    kappa: float
    sigma: float

    def __post_init__(self) -> None:
        positive(self.kappa, "kappa", unit="1/m")
        positive(self.sigma, "sigma", unit="1/m^2")

    @property
    def min_deflection(self) -> float:
        """Deflection of a turn with two full clothoids and no arc [rad]."""
        return self.kappa * self.kappa / self.sigma


def cc_limits(
    vehicle: Vehicle, reserve: float = 0.1, sharpness: float = 1.0, steer_fraction: float = 1.0
) -> CCLimits:
    """``kappa_max`` and ``sigma`` of a vehicle at its nominal speed, with a reserve.

    Parameters
    ----------
    vehicle : Vehicle
        ``wheelbase`` ``l`` [m], ``max_steer`` [rad], ``max_steer_rate`` [rad/s] (``None``:
        a sharpness of ``kappa_max / l``, a clothoid one wheelbase long), ``speed`` [m/s].
    reserve : float
        Fraction of the steering and steering-rate limits kept in reserve, in ``[0, 1)``.
    sharpness : float
        Factor on the sharpness (``> 0``): above 1 the clothoids are shorter than the servo
        allows at nominal speed (the time law then slows the legs).
    steer_fraction : float
        ``kappa_max`` is the curvature of this fraction of the reserved steering limit, in
        ``(0, 1]`` (room for what a polynomial leg adds between two states on an arc).

    Returns
    -------
    CCLimits

    Examples
    --------
    >>> v = Vehicle(wheelbase=0.6, max_steer=0.7, max_steer_rate=1.5)
    >>> lim = cc_limits(v)
    >>> round(1.0 / lim.kappa, 3), round(lim.sigma, 3)
    (0.823, 1.469)
    """
    if not (math.isfinite(reserve) and 0.0 <= reserve < 1.0):
        raise InvalidParameterError(f"reserve must lie in [0, 1), got {reserve!r}")
    positive(sharpness, "sharpness")
    if not (math.isfinite(steer_fraction) and 0.0 < steer_fraction <= 1.0):
        raise InvalidParameterError(f"steer_fraction must lie in (0, 1], got {steer_fraction!r}")
    keep = 1.0 - reserve
    l = vehicle.wheelbase  # noqa: E741 - the paper's symbol
    phi = keep * steer_fraction * vehicle.max_steer
    kappa = math.tan(phi) / l
    rate = vehicle.max_steer_rate
    if rate is None or not math.isfinite(rate):
        sigma = kappa / l
    else:
        sigma = keep * float(rate) * math.cos(phi) ** 2 / (l * vehicle.speed)
    return CCLimits(kappa, sharpness * sigma)


def cc_turn(delta: float, limits: CCLimits) -> list[tuple[float, float, float]]:
    """Pieces ``(length [m], kappa at start, kappa at end [1/m])`` of a CC turn of signed
    deflection ``delta`` [rad] (positive: left): clothoid, arc (if ``|delta|`` is at least
    :attr:`CCLimits.min_deflection`), clothoid; no piece for ``delta = 0``.

    Examples
    --------
    >>> lim = CCLimits(kappa=1.0, sigma=1.0)
    >>> [tuple(round(v, 6) for v in p) for p in cc_turn(math.pi / 2, lim)]
    [(1.0, 0.0, 1.0), (0.570796, 1.0, 1.0), (1.0, 1.0, 0.0)]
    """
    a = abs(float(delta))
    if a == 0.0:
        return []
    sgn = 1.0 if delta > 0 else -1.0
    peak = min(limits.kappa, math.sqrt(a * limits.sigma))
    ls = peak / limits.sigma
    arc = max(a - peak * peak / limits.sigma, 0.0) / peak
    k = sgn * peak
    out = [(ls, 0.0, k)]
    if arc > 0.0:
        out.append((arc, k, k))
    out.append((ls, k, 0.0))
    return out


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class CCPath:
    """A continuous-curvature path of the rear axle: pieces of linear curvature.

    Attributes
    ----------
    start : (float, float, float)
        ``(x, y, theta)`` [m, m, rad] where it starts.
    pieces : numpy.ndarray, shape (n, 3)
        ``(length [m], kappa at start, kappa at end [1/m])`` of each piece (curvature linear in
        arc length along a piece: clothoids, arcs, straights).
    deflections : (float, float)
        Signed deflections of the two turns [rad].
    straight : float
        Length of the straight between them [m].
    """

    start: tuple[float, float, float]
    pieces: FloatArray
    deflections: tuple[float, float]
    straight: float

    @property
    def length(self) -> float:
        """Total length [m]."""
        return float(np.sum(self.pieces[:, 0]))


def cc_turn_from(
    kappa0: float, delta: float, limits: CCLimits
) -> list[tuple[float, float, float]]:
    """Pieces of a turn that starts at curvature ``kappa0`` [1/m] (``|kappa0| <= kappa_max``),
    ends at curvature 0 and turns the heading by the signed ``delta`` [rad]: a clothoid from
    ``kappa0`` to a peak ``k`` (an arc at ``k`` if ``|k|`` reaches ``kappa_max``), a clothoid
    from ``k`` to 0. ``k`` has the sign of the turning still needed after straightening
    (``delta - kappa0 |kappa0| / (2 sigma)``); ``cc_turn_from(0, delta)`` is :func:`cc_turn`.

    Examples
    --------
    >>> lim = CCLimits(kappa=1.0, sigma=1.0)
    >>> pcs = cc_turn_from(1.0, 0.5, lim)  # from full lock, straighten: exactly 0.5 rad
    >>> [tuple(round(v, 6) for v in p) for p in pcs]
    [(1.0, 1.0, 0.0)]
    """
    k0 = float(kappa0)
    sg = limits.sigma
    km = limits.kappa
    if k0 == 0.0:
        return cc_turn(delta, limits)
    k0 = max(-km, min(km, k0))
    rest = float(delta) - k0 * abs(k0) / (2.0 * sg)  # deflection beyond straightening
    if abs(rest) < 1e-15:
        return [(abs(k0) / sg, k0, 0.0)]
    s = 1.0 if rest > 0 else -1.0
    if s * k0 > 0:  # on the same way: (k^2 - k0^2) / 2 sg + k^2 / 2 sg = |delta|
        k2 = sg * abs(float(delta)) + 0.5 * k0 * k0
    else:  # through zero to the other side: k^2 / sg = |rest|
        k2 = sg * abs(rest)
    peak = min(km, math.sqrt(max(k2, 0.0)))
    k = s * peak
    out = [(abs(k - k0) / sg, k0, k)]
    # deflection of the two ramps, the rest on an arc at k
    ramps = 0.5 * (k0 + k) * abs(k - k0) / sg + 0.5 * k * abs(k) / sg
    arc = (float(delta) - ramps) / k if k != 0.0 else 0.0
    if arc > 1e-12:
        out.append((arc, k, k))
    out.append((abs(k) / sg, k, 0.0))
    return [pc for pc in out if pc[0] > 0.0]


def _pieces(
    d1: float, p: float, d2: float, limits: CCLimits, ka: float = 0.0, kb: float = 0.0
) -> list[tuple[float, float, float]]:
    out = cc_turn_from(ka, d1, limits)
    if p != 0.0:
        out.append((p, 0.0, 0.0))
    last = [(ln, k1, k0) for ln, k0, k1 in reversed(cc_turn_from(kb, d2, limits))]
    return out + last


def _advance(
    pose: tuple[float, float, float], piece: tuple[float, float, float], fractions: FloatArray
) -> FloatArray:
    """States ``(x, y, theta, kappa)`` at the fractions (sorted, in ``[0, 1]``) of a piece."""
    length, k0, k1 = piece
    x0, y0, t0 = pose
    dk = k1 - k0

    def heading(s: FloatArray) -> FloatArray:
        return t0 + k0 * s + 0.5 * dk * s * s / length if length != 0.0 else t0 + 0.0 * s

    out = np.empty((fractions.size, 4))
    x, y, prev = x0, y0, 0.0
    for j, f in enumerate(fractions):
        s1 = f * length
        span = s1 - prev
        if span != 0.0:
            turn = max(abs(k0), abs(k1)) * abs(span)  # bounds the heading change
            n = max(1, math.ceil(turn / _MAX_DTH))
            edges = prev + span * np.arange(n + 1) / n
            h = np.diff(edges)
            nodes = edges[:-1, None] + h[:, None] * _GL_X[None, :]
            th = heading(nodes)
            wts = h[:, None] * _GL_W[None, :]
            x += float(np.sum(wts * np.cos(th)))
            y += float(np.sum(wts * np.sin(th)))
        prev = s1
        out[j] = (x, y, float(heading(np.array(s1))), k0 + dk * f)
    return out


def _end(
    start: tuple[float, float, float], pieces: list[tuple[float, float, float]]
) -> tuple[float, float, float]:
    """End pose of a sequence of pieces (closed form on straights and arcs)."""
    x, y, t = start
    for length, k0, k1 in pieces:
        if k0 == k1:
            if abs(k0) < 1e-12:
                x += length * math.cos(t)
                y += length * math.sin(t)
            else:
                t1 = t + k0 * length
                x += (math.sin(t1) - math.sin(t)) / k0
                y += (math.cos(t) - math.cos(t1)) / k0
                t = t1
            continue
        n = max(1, math.ceil(max(abs(k0), abs(k1)) * length / _MAX_DTH))
        h = length / n
        sn = ((np.arange(n)[:, None] + _GL_X[None, :]) * h).ravel()
        th = t + k0 * sn + (0.5 * (k1 - k0) / length) * sn * sn
        w = np.tile(_GL_W, n) * h
        x += float(w @ np.cos(th))
        y += float(w @ np.sin(th))
        t += 0.5 * (k0 + k1) * length
    return x, y, t


def cc_path(
    start: tuple[float, float, float] | Pose,
    goal: tuple[float, float, float] | Pose,
    limits: CCLimits,
    *,
    kappa_start: float = 0.0,
    kappa_goal: float = 0.0,
    accept: Callable[[CCPath], bool] | None = None,
) -> CCPath | None:
    """The shortest CSC continuous-curvature path between two poses that ``accept`` takes.

    Parameters
    ----------
    start, goal : (x, y, theta)
        Rear-axle poses [m, m, rad].
    limits : CCLimits
    kappa_start, kappa_goal : float
        Curvature at the start and at the goal [1/m] (clipped to ``kappa_max``): the first
        turn starts there (:func:`cc_turn_from`), the last ends there.
    accept : callable, optional
        ``accept(path) -> bool``: only paths it accepts are returned (e.g. inside ``Omega``).

    Returns
    -------
    CCPath or None
        ``None`` when no CSC path (or none accepted) was found.

    Examples
    --------
    A U-turn 4 m wide: two CC turns of 90 degrees and a straight between them.

    >>> path = cc_path((0.0, 0.0, 0.0), (0.0, 4.0, math.pi), CCLimits(1.0, 1.0))
    >>> [round(d, 4) for d in path.deflections], round(path.straight, 4) >= 0.0
    ([1.5708, 1.5708], True)
    """
    s = _pose_tuple(start)
    g = _pose_tuple(goal)
    if len(s) != 3 or len(g) != 3 or not all(math.isfinite(v) for v in s + g):
        raise InvalidParameterError(f"start and goal must be finite (x, y, theta), got {s}, {g}")
    # Dubins words of the radius whose circle the CC turns' ends lie on: the initial guesses
    r_eq = _equivalent_radius(limits)
    km = limits.kappa
    ka = max(-km, min(km, float(kappa_start)))
    kb = max(-km, min(km, float(kappa_goal)))
    guesses: list[tuple[float, float, float]] = []
    for path in dubins_paths(Pose(*s), Pose(*g), r_eq):
        if path.word[1] != "S":
            continue
        sg = [1.0 if ch == "L" else -1.0 for ch in path.word]
        t, p, q = path.lengths
        guesses.append((sg[0] * t, p * r_eq, sg[2] * q))
    found: list[CCPath] = []
    for d1, p, d2 in guesses:
        total = d1 + d2
        sol = _newton(s, g, d1, p, total, limits, ka, kb)
        if sol is None:
            continue
        d1, p = sol
        if p < -1e-9:
            continue
        p = max(p, 0.0)
        d2 = total - d1
        pcs = _pieces(d1, p, d2, limits, ka, kb)
        cand = CCPath(s, np.array(pcs, dtype=float).reshape(-1, 3), (d1, d2), p)
        if any(abs(c.length - cand.length) < 1e-9 for c in found):
            continue
        found.append(cand)
    found.sort(key=lambda c: c.length)
    for cand in found:
        if accept is None or accept(cand):
            return cand
    return None


def _pose_tuple(q: tuple[float, float, float] | Pose) -> tuple[float, ...]:
    if isinstance(q, Pose):
        return (float(q.x), float(q.y), float(q.theta))
    return tuple(float(v) for v in q)


def _equivalent_radius(limits: CCLimits) -> float:
    """Radius of the circle on which a full CC turn's end poses lie (``R_Omega``)."""
    k, sg = limits.kappa, limits.sigma
    ls = k / sg
    st = _advance((0.0, 0.0, 0.0), (ls, 0.0, k), np.array([1.0]))[0]
    cx = st[0] - math.sin(st[2]) / k
    cy = st[1] + math.cos(st[2]) / k
    return math.hypot(cx, cy)


def _newton(
    s: tuple[float, ...],
    g: tuple[float, ...],
    d1: float,
    p: float,
    total: float,
    limits: CCLimits,
    ka: float = 0.0,
    kb: float = 0.0,
) -> tuple[float, float] | None:
    """Solve ``end(d1, p, total - d1) = goal`` (positions) by damped Newton steps."""
    start = (s[0], s[1], s[2])

    def res(a: float, b: float) -> np.ndarray:
        e = _end(start, _pieces(a, b, total - a, limits, ka, kb))
        return np.array([e[0] - g[0], e[1] - g[1]])

    x = np.array([d1, p], dtype=float)
    f = res(*x)
    for _ in range(_NEWTON_ITERS):
        err = float(np.hypot(*f))
        if err < _NEWTON_TOL:
            return float(x[0]), float(x[1])
        h = 1e-7
        jac = np.empty((2, 2))
        for k in range(2):
            xp = x.copy()
            xp[k] += h
            jac[:, k] = (res(*xp) - f) / h
        try:
            step = np.linalg.solve(jac, -f)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(step)):
            return None
        lam = 1.0
        while lam > 1e-3:
            xn = x + lam * step
            fn = res(*xn)
            if float(np.hypot(*fn)) < err:
                x, f = xn, fn
                break
            lam *= 0.5
        else:
            return None
    return (float(x[0]), float(x[1])) if float(np.hypot(*f)) < 1e-6 else None


def cc_sample(path: CCPath, step: float) -> FloatArray:
    """States ``(x, y, theta, kappa)`` along a path, at most ``step`` [m] apart, ends included.

    Returns
    -------
    numpy.ndarray, shape (k, 4)
    """
    positive(step, "step", unit="m")
    pose = path.start
    rows = [np.array([[pose[0], pose[1], pose[2], path.pieces[0, 1] if len(path.pieces) else 0.0]])]
    for pc in path.pieces:
        n = max(1, math.ceil(pc[0] / step))
        st = _advance(pose, (float(pc[0]), float(pc[1]), float(pc[2])), np.arange(1, n + 1) / n)
        rows.append(st)
        pose = (float(st[-1, 0]), float(st[-1, 1]), float(st[-1, 2]))
    return np.vstack(rows)


def cc_states(path: CCPath, max_turn: float = math.pi / 4, min_gap: float = 0.0) -> FloatArray:
    """Interior states ``(x, y, theta, kappa)`` of a path for via poses.

    At every junction of two pieces, and inside a piece every ``max_turn`` [rad] of heading
    change (arcs); a state closer than ``min_gap`` [m] (arc length) to the previous kept state
    or to the path's end is dropped (the end itself is not returned).

    Returns
    -------
    numpy.ndarray, shape (k, 4)
    """
    positive(max_turn, "max_turn", unit="rad")
    pose = path.start
    out: list[FloatArray] = []
    s_prev, s_now = 0.0, 0.0
    total = path.length
    for pc in path.pieces:
        length, k0, k1 = (float(v) for v in pc)
        turn = 0.5 * (abs(k0) + abs(k1)) * length
        n = max(1, math.ceil(turn / max_turn - 1e-9))
        fr = np.arange(1, n + 1) / n
        st = _advance(pose, (length, k0, k1), fr)
        for j, f in enumerate(fr):
            s = s_now + f * length
            if s - s_prev >= min_gap and total - s >= max(min_gap, 1e-9):
                out.append(st[j])
                s_prev = s
        s_now += length
        pose = (float(st[-1, 0]), float(st[-1, 1]), float(st[-1, 2]))
    return np.array(out).reshape(-1, 4)
