"""Reference copy of the ``interval`` solver before its fused kernel (commit 311ea51).

Kept verbatim (per-step numpy code, one call per quantity) as the oracle of the property test in
``tests/trajectory/test_interval_kernel.py``: the fused kernel of
:mod:`coverage_opt.trajectory.solvers.interval` must give the same intervals and the same answer
up to round-off. Not used by the package.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.trajectory.problem import GRAZE_TOL, TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers.base import COMMON_OPTIONS, check_options, make_result
from coverage_opt.types import FloatArray

_PARABOLIC_STEPS = 3
_NEWTON_STEPS = 8
_TIE_RTOL = 1e-9


# ---------------------------------------------------------------------------- obstacles
def _root_values(problem: TrajectoryProblem) -> tuple[FloatArray, FloatArray]:
    """``a-`` and ``a+`` at the samples, with the ``d = 0`` limits and inactive rows neutral."""
    dy0, d, w, active = problem.lateral0, problem.lateral1, problem.half_width, problem.active
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = -1.0 / d
        a_minus = (dy0 - w) * inv
        a_plus = (dy0 + w) * inv
    zero = d == 0.0
    if zero.any():
        # d = 0 (leg ends): the condition does not depend on alpha. Inside the inflated disc
        # -> the whole line; clear with Dy0 >= 0 -> limits +inf (the forbidden interval
        # reaches +inf nearby), Dy0 < 0 -> -inf.
        inside = np.abs(dy0) < w - GRAZE_TOL  # round-off at a grazing re-plan is not inside
        limit = np.where(dy0 >= 0.0, np.inf, -np.inf)
        a_minus = np.where(zero, np.where(inside, -np.inf, limit), a_minus)
        a_plus = np.where(zero, np.where(inside, np.inf, limit), a_plus)
    a_minus = np.where(active, a_minus, np.inf)
    a_plus = np.where(active, a_plus, -np.inf)
    return a_minus, a_plus


def _refine_min(fun, b, lo, hi, h, best):
    """Shrinking-stencil parabolic refinement of a minimum (vectorised over rows).

    Step ``k`` fits the parabola through ``(b - h_k, b, b + h_k)`` (clipped into the window
    ``[lo, hi]``), moves ``b`` to its vertex (clipped into the stencil) and shrinks
    ``h_{k+1} = h_k / 10``: a finite-difference Newton step on ``f'``, so the vertex error
    falls like ``h_k^2`` and the value error like ``h_k^4``. Every evaluated value is a true
    value of ``f``, so the returned minimum (the smallest value seen, never larger than
    ``best``) can only approach the true minimum from above.
    """
    for _ in range(_PARABOLIC_STEPS):
        a = np.maximum(b - h, lo)
        c = np.minimum(b + h, hi)
        fa, fb, fc = fun(np.stack([a, b, c]))
        np.minimum(best, np.fmin(np.fmin(fa, fb), fc), out=best)
        ba, bc = b - a, b - c
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            p = ba * (fb - fc)  # inf - inf where a stencil point is off the horizon: nan
            q = bc * (fb - fa)
            v = b - (ba * p - bc * q) / (2.0 * (p - q))
        b = np.clip(np.where(np.isfinite(v), v, b), a, c)
        h = h * 0.1
    fb = fun(b[None, :])[0]
    np.minimum(best, np.where(np.isfinite(fb), fb, np.inf), out=best)
    return best


def obstacle_intervals(problem: TrajectoryProblem) -> tuple[FloatArray, FloatArray]:
    """Forbidden open interval ``(a_lo_i, a_hi_i)`` of ``alpha`` per obstacle.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), shape (n,)
        ``a_lo``, ``a_hi`` [m]; ``(inf, -inf)`` (empty) for obstacles with an empty window,
        ``(-inf, inf)`` when the robot is already inside the inflated disc.
    """
    n, m = problem.n_obstacles, problem.n_samples
    if n == 0:
        return np.empty(0), np.empty(0)
    a_minus, a_plus = _root_values(problem)
    # minimise a- and -a+ in one vectorised pass: rows 0..n-1 and n..2n-1
    ff = np.concatenate([a_minus, -a_plus])
    jj = np.argmin(ff, axis=1)
    rows = np.arange(2 * n)
    best = ff[rows, jj]
    sel = np.flatnonzero(np.isfinite(best))
    if sel.size:
        obst = sel % n
        # refine in the sampling variable u: the chord angle psi where the obstacle moves
        # relative to the robot in x (smooth there), else time
        angles = problem.angle_window[obst]
        angular = np.isfinite(angles[:, 0])
        all_angular = bool(angular.all())
        j_sel = jj[sel]
        frac = np.linspace(0.0, 1.0, m)[j_sel]  # the builder's grid: psi_lo + (psi_hi - psi_lo) f
        start = np.where(
            angular, angles[:, 0] + (angles[:, 1] - angles[:, 0]) * frac, problem.tau[obst, j_sel]
        )
        u_lo = np.where(angular, np.minimum(angles[:, 0], angles[:, 1]), problem.window[obst, 0])
        u_hi = np.where(angular, np.maximum(angles[:, 0], angles[:, 1]), problem.window[obst, 1])
        h = (u_hi - u_lo) / (m - 1)
        # a- = (Dy0 - w)/|d| on rows < n;  -a+ = (-Dy0 - w)/|d| on rows >= n
        sign = np.where(sel < n, 1.0, -1.0)
        cx, cy = problem.obstacle_center[obst].T
        vx, vy = problem.obstacle_velocity[obst].T
        rho = problem.margin[obst]
        fam = problem.family
        z0, v1, x0, inv_len = float(problem.z_now[0]), problem.v1, fam.x0, 1.0 / fam.length
        offset = z0 - cx
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_rel = 1.0 / (v1 - vx)
        coeffs = [float(c) for c in fam.base[::-1]]  # highest power first; base[6] == 0
        horizon = problem.horizon

        def fun(u: FloatArray) -> FloatArray:
            with np.errstate(divide="ignore", invalid="ignore"):
                if all_angular:
                    tau = (rho * np.cos(u) - offset) * inv_rel
                else:
                    tau = np.where(angular, (rho * np.cos(u) - offset) * inv_rel, u)
                z1 = z0 + v1 * tau
                sv = np.clip((z1 - x0) * inv_len, 0.0, 1.0)  # d <= 0 despite round-off
                base = coeffs[1] * sv
                for c in coeffs[2:-1]:
                    base += c
                    base *= sv
                base += coeffs[-1]
                dd = sv * (sv - 1.0)
                if all_angular:
                    w = rho * np.abs(np.sin(u))
                else:
                    dx = z1 - cx - vx * tau
                    w = np.where(
                        angular,
                        rho * np.abs(np.sin(u)),
                        np.sqrt(np.maximum(rho * rho - dx * dx, 0.0)),
                    )
                val = (sign * (base - cy - vy * tau) - w) / -(dd * dd * dd)
            # outside the horizon (tau < 0 or > H) the sample is not part of the problem
            # the one change to the old code: a stencil point exactly at a leg end (d = 0) is
            # neutral (the samples there carry the limits); it divided by a signed zero
            return np.where((tau >= 0.0) & (tau <= horizon) & (dd != 0.0), val, np.inf)

        best[sel] = _refine_min(fun, start, u_lo, u_hi, h, best[sel])
    lo = np.where(problem.window_active, best[:n], np.inf)
    hi = np.where(problem.window_active, -best[n:], -np.inf)
    return lo, hi


# ---------------------------------------------------------------------------- steering
class _Steering:
    """Per-sample steering data (``2 k`` rows: ``+F''`` then ``-F''``) and its intervals.

    :meth:`outer` gives, in closed form, intervals that contain the exact forbidden ones (the
    roots of the Bernoulli minorant); :meth:`refine` turns chosen rows into the exact ones.
    """

    def __init__(self, problem: TrajectoryProblem) -> None:
        k = problem.n_steer
        sig = np.repeat([1.0, -1.0], k)
        self.b1 = np.concatenate([problem.slope_base, problem.slope_base])
        self.d1 = np.concatenate([problem.slope_dir, problem.slope_dir])
        self.b2 = sig * np.concatenate([problem.curv_base, problem.curv_base])  # sigma F''
        self.d2 = sig * np.concatenate([problem.curv_dir, problem.curv_dir])
        self.kk = np.concatenate([problem.steer_bound, problem.steer_bound])
        self.left = np.full(2 * k, np.inf)
        self.right = np.full(2 * k, -np.inf)
        self.exact = np.ones(2 * k, dtype=bool)  # rows whose interval is exact

    def outer(self, within: tuple[float, float]) -> None:
        """Fill every row: exact for ``d1 = 0`` (linear), the minorant's interval otherwise."""
        b1, d1, b2, d2, kk = self.b1, self.d1, self.b2, self.d2, self.kk
        left, right = self.left, self.right
        lin = d1 == 0.0
        if lin.any():
            # d1 = 0: phi = c - d2 alpha is linear; forbidden where phi < 0 (a ray, all, none)
            c = kk * (1.0 + b1 * b1) ** 1.5 - b2
            with np.errstate(divide="ignore", invalid="ignore"):
                root = c / d2
            up = lin & (d2 > 0.0)  # alpha > root
            dn = lin & (d2 < 0.0)  # alpha < root
            bad = lin & (d2 == 0.0) & (c < 0.0)
            left[up], right[up] = root[up], np.inf
            left[dn], right[dn] = -np.inf, root[dn]
            left[bad], right[bad] = -np.inf, np.inf
        # Bernoulli minorant psi = A a^2 + B a + C <= phi ((1+x)^1.5 >= 1 + 1.5 x): the
        # forbidden set {phi < 0} lies inside {psi < 0}
        qa = 1.5 * kk * d1 * d1
        qb = 3.0 * kk * b1 * d1 - d2
        qc = kk * (1.0 + 1.5 * b1 * b1) - b2
        disc = qb * qb - 4.0 * qa * qc
        cand = (~lin) & (disc > 0.0)
        if not cand.any():
            return
        sq = np.sqrt(np.where(cand, disc, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            qq = -0.5 * (qb + np.copysign(sq, qb))
            r1, r2 = qq / qa, qc / qq
        lo_b, hi_b = np.minimum(r1, r2), np.maximum(r1, r2)
        # intervals that cannot meet the allowed range are irrelevant: left empty
        cand &= (hi_b >= within[0]) & (lo_b <= within[1])
        left[cand] = lo_b[cand]
        right[cand] = hi_b[cand]
        self.exact[cand] = False

    def refine(self, rows: np.ndarray) -> None:
        """Exact intervals of ``rows`` (outer ones): existence test, then Newton."""
        b1, d1, b2, d2, kk = (a[rows] for a in (self.b1, self.d1, self.b2, self.d2, self.kk))
        # minimiser of the convex phi: 3 k u sqrt(1 + u^2) d1 = d2, in closed form for u
        q = d2 / (3.0 * kk * d1)
        u_min = np.sign(q) * np.sqrt(0.5 * (np.sqrt(1.0 + 4.0 * q * q) - 1.0))
        x_min = (u_min - b1) / d1
        phi_min = kk * (1.0 + u_min * u_min) ** 1.5 - (b2 + d2 * x_min)
        exists = phi_min < 0.0
        # Newton from the minorant's roots (outside phi's roots): monotone, never crosses them
        x = np.stack([np.minimum(self.left[rows], x_min), np.maximum(self.right[rows], x_min)])
        c3 = 3.0 * kk * d1
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for _it in range(_NEWTON_STEPS):
                u = b1 + d1 * x
                r = 1.0 + u * u
                sr = np.sqrt(r)
                step = (kk * r * sr - b2 - d2 * x) / (c3 * u * sr - d2)
                step[~np.isfinite(step)] = 0.0
                x -= step
                if np.all(np.abs(step) <= 1e-12 * (1.0 + np.abs(x))):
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
    b1, d1, bound = problem.slope_base, problem.slope_dir, problem.heading_bound
    fixed = d1 == 0.0
    if np.any(fixed & (np.abs(b1) > bound)):
        return np.inf, -np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        ra = (-bound - b1) / d1
        rb = (bound - b1) / d1
    lo = np.where(fixed, -np.inf, np.minimum(ra, rb))
    hi = np.where(fixed, np.inf, np.maximum(ra, rb))
    return float(np.max(lo, initial=-np.inf)), float(np.min(hi, initial=np.inf))


# ---------------------------------------------------------------------------- selection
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
    start = np.ones(lo.size, dtype=bool)
    start[1:] = lo[1:] >= reach[:-1]
    first = np.flatnonzero(start)
    last = np.append(first[1:] - 1, lo.size - 1)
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


class ReferenceIntervalSolver:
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
        start = time.perf_counter()
        obs_lo, obs_hi = obstacle_intervals(problem)
        h_lo, h_hi = heading_range(problem)
        st = _Steering(problem)
        st.outer((h_lo, h_hi))
        fixed_lo = np.concatenate([obs_lo, [-np.inf, h_hi]])
        fixed_hi = np.concatenate([obs_hi, [h_lo, np.inf]])
        target = problem.alpha_star
        while True:
            lo, hi = merge_intervals(
                np.concatenate([fixed_lo, st.left]), np.concatenate([fixed_hi, st.right])
            )
            k = int(np.searchsorted(lo, target, side="left")) - 1
            if k < 0 or not target < hi[k]:
                break  # alpha_star is feasible
            # outer steering intervals inside the component holding alpha_star: make exact
            rows = np.flatnonzero(~st.exact & (st.left < hi[k]) & (st.right > lo[k]))
            if rows.size == 0:
                break  # the component is made of exact intervals only
            st.refine(rows)
        alpha, side = nearest_feasible(lo, hi, target, opts["prefer"] or "low")
        elapsed = time.perf_counter() - start
        details = {
            "side": side,
            "alpha_star": problem.alpha_star,
            "obstacle_intervals": np.stack([obs_lo, obs_hi], axis=1).tolist(),
            "forbidden": np.stack([lo, hi], axis=1).tolist(),
        }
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
