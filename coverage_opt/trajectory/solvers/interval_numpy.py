"""The numpy obstacle pass of the ``interval`` solver: sampled roots and their refinement.

What it computes is described in :mod:`coverage_opt.trajectory.solvers.interval` (items 1 and
"Implementation"): the roots ``a-`` / ``-a+`` of every (obstacle, sample) row with the ``d = 0``
limits of the leg ends (:func:`root_values`), then the local scan and the shrinking parabolic
steps around each row's best sample (:func:`refine`), all rows at once. The compiled pass
(:mod:`~coverage_opt.trajectory.solvers.interval_jit`) computes the same values as loops.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from coverage_opt.trajectory.clearance import GRAZE_TOL, _unit_grid
from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.types import FloatArray

__all__ = ["root_values", "refine", "PARABOLIC_STEPS", "SCAN_OFFSETS", "SINGULAR", "IGNORE"]

PARABOLIC_STEPS = 4
_SCAN = 17  # points of the local scan over the two grid cells around the best sample (odd)
SCAN_OFFSETS = np.linspace(-1.0, 1.0, _SCAN)[:, None]
_STENCIL = np.array([[-1.0], [0.0], [1.0]])
SINGULAR = 1e6  # stencil value jump (relative to 1 + |f(b)|) taken as a singularity
_SIGN2 = np.array([[1.0], [-1.0]])  # the two sides: a- and -a+

# ---------------------------------------------------------------------------- obstacles
# Everything below works on all (side, obstacle) rows at once: row ``r < n`` minimises ``a-`` of
# obstacle ``r``, row ``n + r`` minimises ``-a+``. numpy's per-call overhead (~0.5 us), not the
# arithmetic, sets the cost at these sizes, so the kernel is written to a small, fixed number of
# array operations per problem: no Python loop over obstacles or samples, no ``np.stack`` /
# ``np.clip`` / ``np.linspace`` wrappers in the hot path, one ``np.errstate`` per public call,
# and per-row constants broadcast once to the stencil shape (broadcasting inside a ufunc costs
# about twice a same-shape operation on small arrays).

IGNORE: dict[str, Any] = {"divide": "ignore", "invalid": "ignore", "over": "ignore"}


def root_values(problem: TrajectoryProblem) -> FloatArray:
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


_HALF5 = np.array([0.5, 0.5, 0.5, 0.5, 1.0])[:, None, None]  # the five angles, see _Angular


class _Angular:
    """The chord-angle form of every row (:func:`_stencil_constants`), laid out so that one
    evaluation at points ``u`` of shape ``(P, rows)`` is about twenty array operations.

    The five sines an evaluation needs (``sin((u +- psi_0)/2)``, ``sin((u +- psi_1)/2)``,
    ``sin u``) are one ``sin`` of a ``(5, P, rows)`` array, ``u/2 +- psi/2`` and ``u`` made by one
    multiply and one add (``0.5 (u + c) == 0.5 u + 0.5 c`` exactly: halving is exact); ``s`` and
    ``1 - s`` are one ``(2, P, rows)`` product-and-shift. Every value is that of the formulas of
    :func:`_stencil_constants`, operation for operation in the same order (so the same bits);
    the per-row constants are broadcast once per stencil height.
    """

    __slots__ = ("shift", "scale2", "offset2", "poly")

    def __init__(self, k: FloatArray, heights: tuple[int, ...]) -> None:
        rows = k.shape[1]
        shift = np.zeros((5, 1, rows))
        shift[0, 0] = 0.5 * k[9]
        shift[1, 0] = -0.5 * k[9]
        shift[2, 0] = 0.5 * k[11]
        shift[3, 0] = -0.5 * k[11]
        self.shift = shift
        self.scale2 = np.array((-2.0 * k[1], 2.0 * k[1]))[:, None, :]
        self.offset2 = np.array((k[10], k[12]))[:, None, :]
        coeffs = k[2:9]  # C5..C0, rho
        self.poly: dict[int, FloatArray] = {1: coeffs[:, None, :]}
        for h in heights:
            full = np.empty((7, h, rows))
            full[...] = coeffs[:, None, :]
            self.poly[h] = full

    def __call__(self, u: FloatArray) -> FloatArray:
        """``a-`` / ``-a+`` at ``u`` (shape ``(P, rows)`` with ``P`` a prepared height, or
        ``(rows,)``); ``+inf`` off the leg (never ``nan``)."""
        x = u * _HALF5
        x += self.shift
        np.sin(x, out=x)
        sr = x[0:4:2] * x[1:4:2]  # sin((u+p)/2) sin((u-p)/2) for s and for 1 - s
        sr *= self.scale2
        sr += self.offset2
        s = sr[0]
        c = self.poly[u.shape[0] if u.ndim == 2 else 1]
        acc = c[0] * s
        acc += c[1]
        acc *= s
        acc += c[2]
        acc *= s
        acc += c[3]
        acc *= s
        acc += c[4]
        acc *= s
        acc += c[5]
        acc -= c[6] * x[4]  # rho sin u (u in [0, pi]: sin >= 0)
        # |d| = (s (1 - s))^3 > 0 inside the leg; at its ends (d = 0) the value is left to the
        # samples, which carry the limits there (with GRAZE_TOL), outside the horizon +inf
        dd = s * sr[1]
        d3 = dd * dd
        d3 *= dd
        acc /= d3
        return np.where(d3 > 0.0, acc, np.inf)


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


def refine(problem: TrajectoryProblem, best: FloatArray, jj: np.ndarray) -> FloatArray:
    """Local scan + shrinking-stencil parabolic refinement of every finite row minimum.

    A scan of ``_SCAN`` points over ``b +- h`` (the two grid cells around the best sample,
    clipped into the window ``[lo, hi]`` of the sampling variable) picks the start; step ``k``
    fits the parabola through ``(b - h_k, b, b + h_k)`` (``h_0`` the scan spacing, clipped into
    the window), moves ``b`` to its vertex (clipped into the stencil; the best stencil point
    when the stencil is singular or concave) and shrinks ``h_{k+1} = h_k / 10``: a
    finite-difference Newton step on ``f'``, so the vertex error falls like ``h_k^2`` and the
    value error like ``h_k^4``. Every evaluated value is a true value of ``f``, so the returned
    minimum (the smallest value seen, never larger than ``best``) can only approach the true
    minimum from above. Rows whose sampled minimum is not finite are returned unchanged.
    """
    n, m = problem.n_obstacles, problem.n_samples
    finite = np.isfinite(best)
    # sampling variable u per obstacle: chord angle psi (relative x motion) or time
    psi = problem.angle_window
    angular = np.isfinite(psi[:, 0])
    frac = _unit_grid(m)
    rows = 2 * n
    if angular.all():
        p0 = np.concatenate((psi[:, 0], psi[:, 0]))
        p1 = np.concatenate((psi[:, 1], psi[:, 1]))
        lo_u, hi_u = np.minimum(p0, p1), np.maximum(p0, p1)
        start = p0 + (p1 - p0) * frac[jj]
        general = False
    else:
        win = problem.window
        p0 = np.where(angular, psi[:, 0], win[:, 0])
        p1 = np.where(angular, psi[:, 1], win[:, 1])
        lo_u, hi_u = _twice(np.minimum(p0, p1)), _twice(np.maximum(p0, p1))
        on_grid = _twice(psi[:, 0]) + _twice(psi[:, 1] - psi[:, 0]) * frac[jj]
        sampled = problem.tau[_twice(np.arange(n)), jj]
        ang2 = _twice(angular)
        start = np.where(ang2, on_grid, sampled)
        # rows sampled in time need the general formula; inactive windows (non-finite rows)
        # are never used, whatever their formula
        general = bool(np.any(finite & ~ang2))
    h = (hi_u - lo_u) / (m - 1)
    fun: Any
    if general:
        ang2 = _twice(angular)

        def fun(u: FloatArray) -> FloatArray:
            f = _value_general(problem, u, ang2)
            return np.where(np.isnan(f), np.inf, f)

    else:
        fun = _Angular(_stencil_constants(problem), (3, _SCAN))
    cols = np.arange(rows)
    # local scan of the two grid cells around the best sample: the extreme between coarse
    # samples can be a narrow dip next to a singular window end (|d| -> 0 at a leg end),
    # which the parabolic steps from the sample alone do not reach
    pts = start + SCAN_OFFSETS * h
    np.maximum(pts, lo_u, out=pts)
    np.minimum(pts, hi_u, out=pts)
    f = fun(pts)
    pick = f.argmin(axis=0)
    out = np.minimum(best, f[pick, cols])
    b = pts[pick, cols]
    spread = _STENCIL * (h / (0.5 * (_SCAN - 1)))  # (3, rows): one scan step either side
    for _ in range(PARABOLIC_STEPS):
        # (b - h, b, b + h) clipped into the window (b itself lies inside it)
        stencil = b + spread
        np.maximum(stencil, lo_u, out=stencil)
        np.minimum(stencil, hi_u, out=stencil)
        f = fun(stencil)  # never nan
        np.minimum(out, f.min(axis=0), out=out)
        fb = f[1]
        diff = b - stencil  # (b - a, 0, b - c)
        pq = diff[0::2] * (fb - f)[::-2]  # p = (b - a)(fb - fc), q = (b - c)(fb - fa)
        num = diff[0::2] * pq
        pmq = pq[0] - pq[1]
        v = b - (num[0] - num[1]) / (2.0 * pmq)
        # a stencil reaching the singular end of a window (|d| -> 0 at a leg end, values up to
        # ~1e50) is no parabola, and the vertex of a concave one (p - q >= 0) is a maximum:
        # move to the best stencil point instead (Brent's fallback) and shrink
        regular = np.fmax(f[0], f[2]) - fb <= SINGULAR * (1.0 + np.abs(fb))
        regular &= np.isfinite(v)
        regular &= pmq < 0.0
        b_new = np.where(regular, v, stencil[f.argmin(axis=0), cols])
        np.maximum(b_new, stencil[0], out=b_new)
        np.minimum(b_new, stencil[2], out=b_new)
        # shrink by 10, but not below the step just taken: a vertex far from b (or clipped
        # to the stencil) means the parabola was not yet a good model there
        spread = spread * np.fmax(0.1, np.abs(b_new - b) / spread[2])
        b = b_new
    fb = fun(b[None])[0]
    out = np.minimum(out, np.where(np.isfinite(fb), fb, np.inf))
    return np.where(finite, out, best)
