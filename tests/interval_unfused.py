"""Reference copy of the ``interval`` solver before its single fused pass (issue 18, branch
``drive`` at b22e644): the per-quantity kernel (obstacle roots, local scan and parabolic
refinement, steering minorant and lazy Newton, lazy steering-rate sets), with the merge and
selection helpers of ``solvers/selection.py`` copied in.

Kept verbatim as the oracle of ``tests/trajectory/test_interval_fused.py``: the fused pass of
:mod:`coverage_opt.trajectory.solvers.interval` must give the same intervals and the same answer
to 1e-12. Not used by the package.
"""


from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.trajectory.clearance import GRAZE_TOL, _unit_grid
from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers.base import COMMON_OPTIONS, check_options, make_result
from coverage_opt.trajectory.solvers.interval_rate import rate_interval_at, rate_intervals
from coverage_opt.types import FloatArray

_TIE_RTOL = 1e-9


def merge_intervals(left: FloatArray, right: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Merge open intervals ``(left_i, right_i)`` (empty ones dropped) into disjoint ones.

    Touching intervals ``(a, b)``, ``(b, c)`` stay separate: ``b`` belongs to neither.

    Examples
    --------
    >>> lo, hi = merge_intervals(np.array([0.0, 1.0, 5.0, 2.0]), np.array([2.0, 3.0, 6.0, 1.0]))
    >>> lo.tolist(), hi.tolist()
    ([0.0, 5.0], [3.0, 6.0])
    """
    keep = left < right
    lo, hi = left[keep], right[keep]
    if lo.size == 0:
        return lo, hi
    order = np.argsort(lo, kind="stable")
    lo, hi = lo[order], hi[order]
    reach = np.maximum.accumulate(hi)
    start = np.empty(lo.size, dtype=bool)
    start[0] = True
    np.greater_equal(lo[1:], reach[:-1], out=start[1:])
    first = np.flatnonzero(start)
    last = np.empty_like(first)
    last[:-1] = first[1:] - 1
    last[-1] = lo.size - 1
    return lo[first], reach[last]


def nearest_feasible(
    lo: FloatArray, hi: FloatArray, target: float, prefer: str = "low"
) -> tuple[float | None, str]:
    """Point of ``R \\ union (lo_i, hi_i)`` (merged, sorted) nearest ``target``.

    Returns ``(alpha, side)`` with side ``"free"`` (target feasible), ``"low"`` or ``"high"``;
    ``(None, "none")`` when the feasible set is empty. Exact ties go to ``prefer``.

    Examples
    --------
    >>> nearest_feasible(np.array([-1.0]), np.array([3.0]), 0.0)
    (-1.0, 'low')
    >>> nearest_feasible(np.array([-1.0]), np.array([1.0]), 0.0, prefer="high")
    (1.0, 'high')
    """
    k = int(np.searchsorted(lo, target, side="left")) - 1
    if k < 0 or not target < hi[k]:
        return float(target), "free"
    a, b = float(lo[k]), float(hi[k])
    fin_a, fin_b = np.isfinite(a), np.isfinite(b)
    if not (fin_a or fin_b):
        return None, "none"
    if not fin_b:
        return a, "low"
    if not fin_a:
        return b, "high"
    da, db = target - a, b - target
    tol = _TIE_RTOL * max(1.0, abs(a), abs(b))
    if abs(da - db) <= tol:
        return (a, "low") if prefer == "low" else (b, "high")
    return (a, "low") if da < db else (b, "high")


__all__ = [
    "IntervalSolver",
    "obstacle_intervals",
    "steering_intervals",
    "heading_range",
    "merge_intervals",
    "nearest_feasible",
]

_PARABOLIC_STEPS = 4
_SCAN = 17  # points of the local scan over the two grid cells around the best sample (odd)
_SCAN_OFFSETS = np.linspace(-1.0, 1.0, _SCAN)[:, None]
_STENCIL = np.array([[-1.0], [0.0], [1.0]])
_SINGULAR = 1e6  # stencil value jump (relative to 1 + |f(b)|) taken as a singularity
_SIGN2 = np.array([[1.0], [-1.0]])  # the two sides: a- (+F'') and -a+ (-F'')
_NEWTON_STEPS = 8
_RATE_RTOL = 1e-9  # |u2| above rate_limit (1 + this) at the answer is a violation
_MAX_BRACKETS = 64


# ---------------------------------------------------------------------------- obstacles
# Everything below works on all (side, obstacle) rows at once: row ``r < n`` minimises ``a-`` of
# obstacle ``r``, row ``n + r`` minimises ``-a+``. numpy's per-call overhead (~0.5 us), not the
# arithmetic, sets the cost at these sizes, so the kernel is written to a small, fixed number of
# array operations per problem: no Python loop over obstacles or samples, no ``np.stack`` /
# ``np.clip`` / ``np.linspace`` wrappers in the hot path, one ``np.errstate`` per public call,
# and per-row constants broadcast once to the stencil shape (broadcasting inside a ufunc costs
# about twice a same-shape operation on small arrays).

_IGNORE: dict[str, Any] = {"divide": "ignore", "invalid": "ignore", "over": "ignore"}


def _root_values(problem: TrajectoryProblem) -> FloatArray:
    """``a-`` (rows ``0..n-1``) and ``-a+`` (rows ``n..2n-1``) at the samples, shape (2n, m).

    ``d = 0`` samples (leg ends) get their limits, inactive rows ``+inf`` (neutral for the
    minimum). Call inside ``np.errstate`` (divisions by ``d = 0``).
    """
    dy0, d, w = problem.lateral0, problem.lateral1, problem.half_width
    n, m = d.shape
    inv = -1.0 / d
    # (-(dy0 + w)) * inv == -((dy0 + w) * inv) exactly: the same values as -a+
    ff = np.array((dy0 - w, -(dy0 + w))) * inv
    zero = d == 0.0
    active = problem.window_active
    all_active = bool(active.all())
    if not all_active:
        zero &= problem.active
    if zero.any():
        # d = 0 (leg ends): the condition does not depend on alpha. Inside the inflated disc
        # -> the whole line; clear with Dy0 >= 0 -> limits +inf (the forbidden interval
        # reaches +inf nearby), Dy0 < 0 -> -inf.
        idx = np.nonzero(zero)
        dz, wz = dy0[idx], w[idx]
        inside = np.abs(dz) < wz - GRAZE_TOL  # round-off at a grazing re-plan is not inside
        limit = np.where(dz >= 0.0, np.inf, -np.inf)
        ff[0][idx] = np.where(inside, -np.inf, limit)
        ff[1][idx] = np.where(inside, -np.inf, -limit)
    if not all_active:
        ff[:, ~active] = np.inf
    return ff.reshape(2 * n, m)


def _stencil_constants(problem: TrajectoryProblem) -> FloatArray:
    """Per-row constants of the chord-angle form of ``a-`` / ``-a+``, shape (13, 2n).

    With ``c = cos psi``: ``tau = (rho c - Dx(0)) / (v1 - vx)`` and ``s = tau v1 / D``
    are affine in ``c``, ``s = S0 + S1 c``; the lateral offset
    ``Dy0 = P0(s) - cy - vy tau = P0(s) - cy - vy (D / v1) s`` is a polynomial in ``s`` and
    ``w = rho sin psi``, so that for side ``sigma``

        ``sigma Dy0 - w = sum_j C_j s^j - rho sin psi``,
        ``C_j = sigma b_j`` (``j >= 2``), ``C_1 = sigma (b_1 - vy D / v1)``,
        ``C_0 = sigma (b_0 - cy)``,

    and the value is that over ``|d| = (s (1 - s))^3``. Next to a leg end ``s`` (or ``1 - s``)
    is a tiny difference of ``O(1)`` terms, so :func:`_value_angular` anchors them at the
    window ends ``psi_0`` (time ``tau_0``) and ``psi_1`` (``tau_1``):
    ``s = s(tau_0) - 2 S1 sin((psi + psi_0)/2) sin((psi - psi_0)/2)`` and
    ``1 - s = (1 - s(tau_1)) + 2 S1 sin((psi + psi_1)/2) sin((psi - psi_1)/2)``, exact zeros
    at a window end that is a leg end. Rows: ``S0, S1, C5..C0, rho, psi_0, s(tau_0), psi_1,
    1 - s(tau_1)``.
    """
    n = problem.n_obstacles
    cx, cy = problem.obstacle_center.T
    vy = problem.obstacle_velocity[:, 1]
    rho = problem.margin
    ks = problem.v1 / problem.family.length  # ds / dtau
    scale = ks / (problem.v1 - problem.obstacle_velocity[:, 0])
    base = problem.family.base
    out = np.empty((13, 2, n))
    out[0] = (cx - float(problem.z_now[0])) * scale
    out[1] = rho * scale
    out[2:6] = _SIGN2 * base[5:1:-1, None, None]
    c1 = base[1] - vy / ks
    c0 = base[0] - cy
    out[6, 0] = c1
    out[6, 1] = -c1
    out[7, 0] = c0
    out[7, 1] = -c0
    out[8] = rho
    out[9] = problem.angle_window[:, 0]
    out[10] = problem.window[:, 0] * ks
    out[11] = problem.angle_window[:, 1]
    out[12] = (problem.horizon - problem.window[:, 1]) * ks
    return out.reshape(13, 2 * n)


def _value_angular(u: FloatArray, k: tuple[FloatArray, ...]) -> FloatArray:
    """``a-`` / ``-a+`` at chord angles ``u`` (any shape ending in rows); ``k`` the rows of
    :func:`_stencil_constants`, each broadcast to ``u``'s shape. ``+inf`` off the leg."""
    # s and 1 - s anchored at the window ends (no cancellation next to a leg end)
    s = np.sin(0.5 * (u + k[9]))
    s *= np.sin(0.5 * (u - k[9]))
    s *= -2.0 * k[1]
    s += k[10]
    r = np.sin(0.5 * (u + k[11]))
    r *= np.sin(0.5 * (u - k[11]))
    r *= 2.0 * k[1]
    r += k[12]
    acc = k[2] * s
    acc += k[3]
    acc *= s
    acc += k[4]
    acc *= s
    acc += k[5]
    acc *= s
    acc += k[6]
    acc *= s
    acc += k[7]
    acc -= k[8] * np.sin(u)  # u in [0, pi]: sin >= 0
    # |d|^(1/3): > 0 inside the leg; at its ends (d = 0) the value is left to the samples,
    # which carry the limits there (with GRAZE_TOL), and outside the horizon it is +inf
    dd = s * r
    acc /= dd * dd * dd
    return np.where((s > 0.0) & (r > 0.0), acc, np.inf)


def _twice(x: np.ndarray) -> np.ndarray:
    """``x`` repeated for both sides (rows ``0..n-1`` and ``n..2n-1``)."""
    return np.concatenate((x, x))


def _value_general(problem: TrajectoryProblem, u: FloatArray, angular: FloatArray) -> FloatArray:
    """Same as :func:`_value_angular` for rows sampled in time (no relative x motion).

    ``u`` has shape (..., 2n); ``angular`` (2n,) says which rows are chord angles.
    """
    n = problem.n_obstacles
    cx, cy = np.concatenate((problem.obstacle_center, problem.obstacle_center)).T
    vx, vy = np.concatenate((problem.obstacle_velocity, problem.obstacle_velocity)).T
    rho = _twice(problem.margin)
    sign = np.repeat([1.0, -1.0], n)
    fam = problem.family
    z0, v1, horizon = float(problem.z_now[0]), problem.v1, problem.horizon
    # time since the window start and time to the horizon, anchored at the window ends for
    # chord-angle rows (tau - tau_0 = rho (cos u - cos psi_0) / rel, no cancellation next to
    # a leg end; see _stencil_constants)
    p0, p1 = _twice(problem.angle_window[:, 0]), _twice(problem.angle_window[:, 1])
    t0, t1 = _twice(problem.window[:, 0]), _twice(problem.window[:, 1])
    scale = 2.0 * rho / (v1 - vx)
    since = t0 - scale * np.sin(0.5 * (u + p0)) * np.sin(0.5 * (u - p0))
    left = (horizon - t1) + scale * np.sin(0.5 * (u + p1)) * np.sin(0.5 * (u - p1))
    since = np.where(angular, since, u)
    left = np.where(angular, left, horizon - u)
    tau = since
    z1 = z0 + v1 * tau
    ks = v1 / fam.length  # ds / dtau
    s = since * ks
    r = left * ks  # 1 - s
    b = fam.base
    base = ((((b[5] * s + b[4]) * s + b[3]) * s + b[2]) * s + b[1]) * s + b[0]
    dx = z1 - cx - vx * tau
    w = np.where(angular, rho * np.abs(np.sin(u)), np.sqrt(np.maximum(rho * rho - dx * dx, 0.0)))
    dd = s * r
    val = (sign * (base - cy - vy * tau) - w) / (dd * dd * dd)
    # d = 0 (leg ends) and beyond: left to the samples / not part of the problem
    return np.where((s > 0.0) & (r > 0.0), val, np.inf)


def _refine(problem: TrajectoryProblem, best: FloatArray, jj: np.ndarray) -> FloatArray:
    """Local scan + shrinking-stencil parabolic refinement of every finite row minimum.

    A scan of ``_SCAN`` points over ``b +- h`` (the two grid cells around the best sample,
    clipped into the window ``[lo, hi]`` of the sampling variable) picks the start; step ``k``
    fits the parabola through ``(b - h_k, b, b + h_k)`` (``h_0`` the scan spacing, clipped into
    the window), moves ``b`` to its vertex (clipped into the stencil; the best stencil point
    when the stencil is singular or concave) and shrinks ``h_{k+1} = h_k / 10``: a
    finite-difference Newton step on ``f'``, so the vertex error falls like ``h_k^2`` and the
    value error like ``h_k^4``. Every evaluated value is a true value of ``f``, so the returned
    minimum (the smallest value seen, never larger than ``best``) can only approach the true
    minimum from above. Rows whose sampled
    minimum is not finite are returned unchanged.
    """
    n, m = problem.n_obstacles, problem.n_samples
    finite = np.isfinite(best)
    # sampling variable u per obstacle: chord angle psi (relative x motion) or time
    psi = problem.angle_window
    angular = np.isfinite(psi[:, 0])
    frac = _unit_grid(m)
    if angular.all():
        p0, p1 = psi[:, 0], psi[:, 1]
        lo_n, hi_n = np.minimum(p0, p1), np.maximum(p0, p1)
        start = _twice(p0) + _twice(p1 - p0) * frac[jj]
        general = False
    else:
        win = problem.window
        p0 = np.where(angular, psi[:, 0], win[:, 0])
        p1 = np.where(angular, psi[:, 1], win[:, 1])
        lo_n, hi_n = np.minimum(p0, p1), np.maximum(p0, p1)
        on_grid = _twice(psi[:, 0]) + _twice(psi[:, 1] - psi[:, 0]) * frac[jj]
        sampled = problem.tau[_twice(np.arange(n)), jj]
        ang2 = _twice(angular)
        start = np.where(ang2, on_grid, sampled)
        # rows sampled in time need the general formula; inactive windows (non-finite rows)
        # are never used, whatever their formula
        general = bool(np.any(finite & ~ang2))
    lo_u = _twice(lo_n)
    hi_u = _twice(hi_n)
    h = (hi_u - lo_u) / (m - 1)
    rows = 2 * n
    if general:
        ang2 = _twice(angular)

        def fun(u: FloatArray) -> FloatArray:
            return _value_general(problem, u, ang2)

        fun1 = fun_scan = fun
    else:
        consts = _stencil_constants(problem)
        k3 = np.empty((13, 3, rows))
        k3[...] = consts[:, None, :]
        ks = np.empty((13, _SCAN, rows))
        ks[...] = consts[:, None, :]
        rows3, rows1, rows_s = tuple(k3), tuple(consts), tuple(ks)  # the row views, made once

        def fun(u: FloatArray) -> FloatArray:
            return _value_angular(u, rows3)

        def fun1(u: FloatArray) -> FloatArray:
            return _value_angular(u, rows1)

        def fun_scan(u: FloatArray) -> FloatArray:
            return _value_angular(u, rows_s)

    # local scan of the two grid cells around the best sample: the extreme between coarse
    # samples can be a narrow dip next to a singular window end (|d| -> 0 at a leg end),
    # which the parabolic steps from the sample alone do not reach
    cols = np.arange(rows)
    pts = np.minimum(np.maximum(start + _SCAN_OFFSETS * h, lo_u), hi_u)
    f = fun_scan(pts)
    f = np.where(np.isnan(f), np.inf, f)
    pick = f.argmin(axis=0)
    out = np.minimum(best, f[pick, cols])
    b = pts[pick, cols]
    spread = _STENCIL * (h / (0.5 * (_SCAN - 1)))  # (3, rows): one scan step either side
    for _ in range(_PARABOLIC_STEPS):
        # (b - h, b, b + h) clipped into the window (b itself lies inside it)
        stencil = np.minimum(np.maximum(b + spread, lo_u), hi_u)
        f = fun(stencil)
        fa, fb, fc = f[0], f[1], f[2]
        out = np.minimum(out, np.fmin(np.fmin(fa, fb), fc))
        diff = b - stencil
        ba, bc = diff[0], diff[2]
        p = ba * (fb - fc)  # inf - inf where a stencil point is off the horizon: nan
        q = bc * (fb - fa)
        v = b - (ba * p - bc * q) / (2.0 * (p - q))
        # a stencil reaching the singular end of a window (|d| -> 0 at a leg end, values up to
        # ~1e50) is no parabola, and the vertex of a concave one (p - q >= 0) is a maximum:
        # move to the best stencil point instead (Brent's fallback) and shrink
        regular = np.fmax(fa, fc) - fb <= _SINGULAR * (1.0 + np.abs(fb))
        regular &= np.isfinite(v) & (p - q < 0.0)
        fs = np.where(np.isnan(f), np.inf, f)
        low = stencil[fs.argmin(axis=0), cols]
        b_new = np.minimum(np.maximum(np.where(regular, v, low), stencil[0]), stencil[2])
        # shrink by 10, but not below the step just taken: a vertex far from b (or clipped
        # to the stencil) means the parabola was not yet a good model there
        spread = spread * np.fmax(0.1, np.abs(b_new - b) / spread[2])
        b = b_new
    fb = fun1(b)
    out = np.minimum(out, np.where(np.isfinite(fb), fb, np.inf))
    return np.where(finite, out, best)


def obstacle_intervals(problem: TrajectoryProblem) -> tuple[FloatArray, FloatArray]:
    """Forbidden open interval ``(a_lo_i, a_hi_i)`` of ``alpha`` per obstacle.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), shape (n,)
        ``a_lo``, ``a_hi`` [m]; ``(inf, -inf)`` (empty) for obstacles with an empty window,
        ``(-inf, inf)`` when the robot is already inside the inflated disc.
    """
    with np.errstate(**_IGNORE):
        return _obstacle_intervals(problem)


def _obstacle_intervals(problem: TrajectoryProblem) -> tuple[FloatArray, FloatArray]:
    n = problem.n_obstacles
    if n == 0:
        return np.empty(0), np.empty(0)
    ff = _root_values(problem)
    best = ff.min(axis=1)
    if np.isfinite(best).any():
        best = _refine(problem, best, ff.argmin(axis=1))
    active = problem.window_active
    if active.all():
        return best[:n], -best[n:]
    return np.where(active, best[:n], np.inf), np.where(active, -best[n:], -np.inf)


# ---------------------------------------------------------------------------- steering
class _Steering:
    """Per-sample steering data (``2 k`` rows: ``+F''`` then ``-F''``) and its intervals.

    :meth:`outer` gives, in closed form, intervals that contain the exact forbidden ones (the
    roots of the Bernoulli minorant); :meth:`refine` turns chosen rows into the exact ones.
    The ``+-F''`` sides are computed as one (2, k) array (the slope terms broadcast); call the
    methods inside ``np.errstate``.
    """

    def __init__(self, problem: TrajectoryProblem) -> None:
        self.k = problem.n_steer
        self.b1 = problem.slope_base  # (k,), shared by both sides
        self.d1 = problem.slope_dir
        self.kk = problem.steer_bound
        self.b2 = _SIGN2 * problem.curv_base  # (2, k): sigma F''
        self.d2 = _SIGN2 * problem.curv_dir
        self.left = np.full(2 * self.k, np.inf)
        self.right = np.full(2 * self.k, -np.inf)
        self.exact = np.ones(2 * self.k, dtype=bool)  # rows whose interval is exact

    def outer(self, within: tuple[float, float]) -> None:
        """Fill every row: exact for ``d1 = 0`` (linear), the minorant's interval otherwise."""
        b1, d1, b2, d2, kk = self.b1, self.d1, self.b2, self.d2, self.kk
        lin = d1 == 0.0
        any_lin = bool(lin.any())
        left: FloatArray | None = None
        right: FloatArray | None = None
        if any_lin:
            # d1 = 0: phi = c - d2 alpha is linear; forbidden where phi < 0 (a ray, all, none)
            c = kk * (1.0 + b1 * b1) ** 1.5 - b2
            root = c / d2
            up = lin & (d2 > 0.0)  # alpha > root
            dn = lin & (d2 < 0.0)  # alpha < root
            bad = lin & (d2 == 0.0) & (c < 0.0)
            left = np.where(up, root, np.where(dn | bad, -np.inf, np.inf))
            right = np.where(dn, root, np.where(up | bad, np.inf, -np.inf))
        # Bernoulli minorant psi = A a^2 + B a + C <= phi ((1+x)^1.5 >= 1 + 1.5 x): the
        # forbidden set {phi < 0} lies inside {psi < 0}
        qa = 1.5 * kk * d1 * d1
        qb = 3.0 * kk * b1 * d1 - d2
        qc = kk * (1.0 + 1.5 * b1 * b1) - b2
        disc = qb * qb - 4.0 * qa * qc
        cand = disc > 0.0
        if any_lin:
            cand &= ~lin
        sq = np.sqrt(disc)  # nan where disc < 0: those rows are not candidates
        qq = -0.5 * (qb + np.copysign(sq, qb))
        r1, r2 = qq / qa, qc / qq
        lo_b, hi_b = np.minimum(r1, r2), np.maximum(r1, r2)
        # intervals that cannot meet the allowed range are irrelevant: left empty
        cand &= (hi_b >= within[0]) & (lo_b <= within[1])
        if left is not None and right is not None:  # the rows with d1 = 0 (any_lin)
            self.left = np.where(cand, lo_b, left).ravel()
            self.right = np.where(cand, hi_b, right).ravel()
        else:
            self.left = np.where(cand, lo_b, np.inf).ravel()
            self.right = np.where(cand, hi_b, -np.inf).ravel()
        self.exact = ~cand.ravel()

    def refine(self, rows: np.ndarray) -> None:
        """Exact intervals of ``rows`` (outer ones): existence test, then Newton."""
        col = rows % self.k
        b1, d1, kk = self.b1[col], self.d1[col], self.kk[col]
        b2, d2 = self.b2.ravel()[rows], self.d2.ravel()[rows]
        # minimiser of the convex phi: 3 k u sqrt(1 + u^2) d1 = d2, in closed form for u
        q = d2 / (3.0 * kk * d1)
        u_min = np.sign(q) * np.sqrt(0.5 * (np.sqrt(1.0 + 4.0 * q * q) - 1.0))
        x_min = (u_min - b1) / d1
        phi_min = kk * (1.0 + u_min * u_min) ** 1.5 - (b2 + d2 * x_min)
        exists = phi_min < 0.0
        # Newton from the minorant's roots (outside phi's roots): monotone, never crosses them
        x = np.array((np.minimum(self.left[rows], x_min), np.maximum(self.right[rows], x_min)))
        c3 = 3.0 * kk * d1
        # a converged end is frozen: each row's result then does not depend on which other
        # rows are refined with it (the lazy solver refines a subset; the answer must be
        # the all-exact computation's to the bit)
        done = np.zeros(x.shape, dtype=bool)
        for _it in range(_NEWTON_STEPS):
            u = b1 + d1 * x
            r = 1.0 + u * u
            sr = np.sqrt(r)
            step = (kk * r * sr - b2 - d2 * x) / (c3 * u * sr - d2)
            step[~np.isfinite(step) | done] = 0.0
            x -= step
            done |= np.abs(step) <= 1e-12 * (1.0 + np.abs(x))
            if done.all():
                break
        self.left[rows] = np.where(exists, x[0], np.inf)
        self.right[rows] = np.where(exists, x[1], -np.inf)
        self.exact[rows] = True


def steering_intervals(
    problem: TrajectoryProblem, within: tuple[float, float] = (-np.inf, np.inf)
) -> tuple[FloatArray, FloatArray]:
    """Forbidden open intervals of ``alpha`` from the steering samples (exact per sample).

    Parameters
    ----------
    problem : TrajectoryProblem
    within : (float, float)
        Only intervals that can meet this closed range are computed (the others are returned
        empty); the interval solver passes the heading-guard range.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), shape (2 k,)
        Left and right ends (first ``k``: ``F'' > bound``, last ``k``: ``F'' < -bound``);
        empty intervals have ``left >= right``.
    """
    with np.errstate(**_IGNORE):
        st = _Steering(problem)
        st.outer(within)
        rows = np.flatnonzero(~st.exact)
        if rows.size:
            st.refine(rows)
    return st.left, st.right


def heading_range(problem: TrajectoryProblem) -> tuple[float, float]:
    """Closed range of ``alpha`` allowed by the chart guard ``|F'| <= heading_bound``.

    Returns ``(lo, hi)``; ``lo > hi`` when no ``alpha`` is allowed.
    """
    with np.errstate(**_IGNORE):
        return _heading_range(problem)


def _heading_range(problem: TrajectoryProblem) -> tuple[float, float]:
    b1, d1, bound = problem.slope_base, problem.slope_dir, problem.heading_bound
    ra = (-bound - b1) / d1
    rb = (bound - b1) / d1
    lo = np.minimum(ra, rb)
    hi = np.maximum(ra, rb)
    fixed = d1 == 0.0
    if fixed.any():
        if np.any(fixed & (np.abs(b1) > bound)):
            return np.inf, -np.inf
        lo = np.where(fixed, -np.inf, lo)
        hi = np.where(fixed, np.inf, hi)
    return float(lo.max(initial=-np.inf)), float(hi.min(initial=np.inf))


def _pairs(lo: FloatArray, hi: FloatArray) -> list[list[float]]:
    return [[a, b] for a, b in zip(lo.tolist(), hi.tolist(), strict=True)]


class IntervalSolver:
    """The closed-form interval method (see the module docstring); no optional dependency."""

    name = "interval"
    exact = True
    handles_moving_obstacles = True
    has_lower_bound = True
    required_modules: tuple[str, ...] = ()
    default_options: Mapping[str, Any] = dict(COMMON_OPTIONS)

    def is_available(self) -> bool:
        """Always true (numpy only)."""
        return True

    def solve(
        self, problem: TrajectoryProblem, *, options: Mapping[str, Any] | None = None
    ) -> SolverResult:
        """Feasible ``alpha`` nearest ``alpha_star``; ``INFEASIBLE`` when there is none."""
        opts = check_options(self.name, self.default_options, options)
        if problem.free_coefficients != 1:
            raise InvalidParameterError(
                "solver 'interval' is the paper's one-parameter closed form and needs "
                f"free_coefficients = 1, got free_coefficients = {problem.free_coefficients}; "
                "use 'ipopt' or 'socp' for p > 1"
            )
        start = time.perf_counter()
        target = problem.alpha_star
        prefer = opts["prefer"] or "low"
        n_rate = problem.n_rate
        rate_done = np.zeros(n_rate, dtype=bool)  # rate samples with exact forbidden sets
        rate_lo: list[FloatArray] = []
        rate_hi: list[FloatArray] = []
        n_bracketed = 0
        unsettled = False  # the rate loop hit its step cap (never seen; a guard)
        with np.errstate(**_IGNORE):
            obs_lo, obs_hi = _obstacle_intervals(problem)
            h_lo, h_hi = _heading_range(problem)
            st = _Steering(problem)
            st.outer((h_lo, h_hi))
            fixed_lo = np.concatenate((obs_lo, (-np.inf, h_hi)))
            fixed_hi = np.concatenate((obs_hi, (h_lo, np.inf)))
            while True:
                lo, hi = merge_intervals(
                    np.concatenate((fixed_lo, st.left, *rate_lo)),
                    np.concatenate((fixed_hi, st.right, *rate_hi)),
                )
                k = int(np.searchsorted(lo, target, side="left")) - 1
                if k >= 0 and target < hi[k]:
                    # outer steering intervals inside the component holding alpha_star: exact
                    rows = np.flatnonzero(~st.exact & (st.left < hi[k]) & (st.right > lo[k]))
                    if rows.size:
                        st.refine(rows)
                        continue
                # the nearest point of the set without the rate samples not yet exact
                alpha, side = nearest_feasible(lo, hi, target, prefer)
                if alpha is None or n_rate == 0:
                    break
                # steering rate, lazily: exact sets of the samples violated at the answer
                # (a superset's nearest point that meets every sample is the optimum)
                viol = problem.rate_values(alpha) > _RATE_RTOL * problem.rate_limit
                if not viol.any():
                    break
                new = viol & ~rate_done
                if new.any():
                    a, b = rate_intervals(problem, np.flatnonzero(new), (h_lo, h_hi))
                    rate_done |= new
                else:  # a computed set missed this point (rounding): bracket it
                    if n_bracketed >= _MAX_BRACKETS:
                        unsettled = True
                        break
                    j = int(np.flatnonzero(viol)[0])
                    a, b = (np.array([v]) for v in rate_interval_at(problem, j, alpha))
                    n_bracketed += 1
                rate_lo.append(a)
                rate_hi.append(b)
        elapsed = time.perf_counter() - start
        details = {
            "side": side,
            "alpha_star": target,
            "obstacle_intervals": _pairs(obs_lo, obs_hi),
            "forbidden": _pairs(lo, hi),
        }
        if n_rate:
            details["rate_samples_exact"] = int(rate_done.sum())
            details["rate_bracketed"] = n_bracketed
        if unsettled:
            return make_result(
                problem,
                self.name,
                SolverStatus.INACCURATE,
                alpha,
                solve_time_s=elapsed,
                message="steering-rate sets did not settle (rounding); answer not trusted",
                details=details,
            )
        if alpha is None:
            return make_result(
                problem,
                self.name,
                SolverStatus.INFEASIBLE,
                None,
                solve_time_s=elapsed,
                message="the forbidden intervals cover every alpha",
                details=details,
            )
        objective = problem.objective(alpha)
        return make_result(
            problem,
            self.name,
            SolverStatus.OPTIMAL,
            alpha,
            lower_bound=objective,
            solve_time_s=elapsed,
            message="alpha_star feasible" if side == "free" else f"nearest end ({side} side)",
            details=details,
        )
