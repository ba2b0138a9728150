"""``interval``: the paper's closed-form selection of ``a6`` (method notes §4-§5). Pure numpy.

1. **Obstacles.** At each sample of obstacle ``i``'s window the forbidden set is the open
   interval between the roots ``a-(tau) = (Dy0 - w) / |d|`` and ``a+(tau) = (Dy0 + w) / |d|``
   (``d < 0`` inside the leg). Over the connected window their union is one open interval
   ``(a_lo_i, a_hi_i)``, ``a_lo_i = min a-``, ``a_hi_i = max a+`` (method notes §4). Samples
   with ``d = 0`` (the leg's ends) contribute ``+-inf`` limits (obstacle overlapping the start
   or covering the goal) or the whole line (already inside the inflated disc).
   **Refinement beyond the grid:** from the best sample and its two neighbours, three steps of
   safeguarded *successive parabolic interpolation* (the parabolic step of Brent's method,
   bracket kept, no golden-section fallback) on the exact functions ``a-(tau)``, ``a+(tau)``
   (:meth:`TrajectoryProblem.lateral_terms`); a refined value is kept only when it is more
   extreme than every sample, so refinement can only widen the forbidden interval (safe).
   With smooth ``a+-`` the value error after the first step is ``O(dtau^4)`` and shrinks
   superlinearly after. Only the neighbourhood of the best sample is refined: a second local
   extreme between other samples that beats it by less than the sampling error is missed.
2. **Heading guard.** ``|F'| <= heading_bound`` at the steering samples is linear in ``alpha``:
   it allows one closed range ``[h_lo, h_hi]`` (two forbidden rays).
3. **Steering.** At each steering sample the forbidden set of
   ``|F''| > k (1 + F'^2)^(3/2)`` is at most two open intervals: ``F''`` is affine in
   ``alpha`` and ``k (1 + F'^2)^(3/2)`` is convex in ``alpha``, so each of
   ``+-F'' - k(1+F'^2)^(3/2) > 0`` holds on one interval. Its ends are found by Newton's method
   on the convex function ``phi(alpha) = k (1 + F'^2)^(3/2) -+ F''`` started at the roots of
   the Bernoulli minorant ``k (1 + 1.5 F'^2) -+ F''`` (a quadratic): Newton on a convex
   function from outside its roots converges monotonically and never crosses them, so the
   computed intervals always contain the exact ones (safe even if not fully converged).
4. **Selection.** The forbidden intervals are merged; the feasible set is the complement
   (a union of closed intervals). The answer is ``alpha_star`` when feasible, else the nearer
   end of the merged interval containing it; exact ties (relative 1e-9) go to the side the
   previous re-plan took (option ``prefer``), else to ``"low"`` (smaller ``alpha``, the +y /
   left side). Empty feasible set: ``INFEASIBLE``. The index is symmetric about
   ``alpha_star`` (convex quadratic), so this is the global optimum over the feasible set:
   status ``OPTIMAL`` with ``lower_bound = objective``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers.base import COMMON_OPTIONS, check_options, make_result
from coverage_opt.types import FloatArray

__all__ = [
    "IntervalSolver",
    "obstacle_intervals",
    "steering_intervals",
    "heading_range",
    "merge_intervals",
    "nearest_feasible",
]

_PARABOLIC_STEPS = 3
_NEWTON_STEPS = 8
_TIE_RTOL = 1e-9


# ---------------------------------------------------------------------------- obstacles
def _root_values(dy0: FloatArray, d: FloatArray, w: FloatArray, active: np.ndarray):
    """``a-`` and ``a+`` at the samples, with the ``d = 0`` limits and inactive rows neutral."""
    mag = -d
    pos = mag > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        a_minus = np.where(pos, (dy0 - w) / mag, 0.0)
        a_plus = np.where(pos, (dy0 + w) / mag, 0.0)
    # d = 0: the condition does not depend on alpha. Inside the disc -> whole line; clear
    # with Dy0 > 0 -> limits +inf (the forbidden interval reaches +inf nearby); Dy0 < 0 -> -inf.
    inside = np.abs(dy0) < w
    up = dy0 >= 0.0
    a_minus = np.where(pos, a_minus, np.where(inside, -np.inf, np.where(up, np.inf, -np.inf)))
    a_plus = np.where(pos, a_plus, np.where(inside, np.inf, np.where(up, np.inf, -np.inf)))
    a_minus = np.where(active, a_minus, np.inf)
    a_plus = np.where(active, a_plus, -np.inf)
    return a_minus, a_plus


def _refine_min(fun, t: FloatArray, f: FloatArray, j: np.ndarray) -> FloatArray:
    """Successive parabolic interpolation around sample ``j`` of each row (minimisation).

    ``t``, ``f``: (r, m) sample times and values; ``j``: (r,) best sample per row. Returns the
    refined minimum per row (never larger than ``f[j]``).
    """
    r, m = t.shape
    rows = np.arange(r)
    jm = np.clip(j, 1, m - 2)
    a, b, c = t[rows, jm - 1], t[rows, jm], t[rows, jm + 1]
    fa, fb, fc = f[rows, jm - 1], f[rows, jm], f[rows, jm + 1]
    best = f[rows, j].copy()
    for _ in range(_PARABOLIC_STEPS):
        p = (b - a) * (fb - fc)
        q = (b - c) * (fb - fa)
        num = (b - a) * p - (b - c) * q
        den = 2.0 * (p - q)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = b - num / den
        ok = np.isfinite(v) & (den != 0.0)
        v = np.where(ok, np.clip(v, a, c), b)
        fv = fun(v)
        fv = np.where(ok & np.isfinite(fv), fv, np.inf)
        best = np.minimum(best, fv)
        better = fv < fb
        left = v < b
        # keep a bracket (a, b, c) with b the best point so far
        na = np.where(better, np.where(left, a, b), np.where(left, v, a))
        nc = np.where(better, np.where(left, b, c), np.where(left, c, v))
        nfa = np.where(better, np.where(left, fa, fb), np.where(left, fv, fa))
        nfc = np.where(better, np.where(left, fb, fc), np.where(left, fc, fv))
        b = np.where(better, v, b)
        fb = np.where(better, fv, fb)
        a, c, fa, fc = na, nc, nfa, nfc
    return best


def obstacle_intervals(problem: TrajectoryProblem) -> tuple[FloatArray, FloatArray]:
    """Forbidden open interval ``(a_lo_i, a_hi_i)`` of ``alpha`` per obstacle.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), shape (n,)
        ``a_lo``, ``a_hi`` [m]; ``(inf, -inf)`` (empty) for obstacles with an empty window,
        ``(-inf, inf)`` when the robot is already inside the inflated disc.
    """
    n = problem.n_obstacles
    if n == 0:
        return np.empty(0), np.empty(0)
    active = problem.active
    a_minus, a_plus = _root_values(
        problem.lateral0, problem.lateral1, problem.half_width, active
    )
    j_lo = np.argmin(a_minus, axis=1)
    j_hi = np.argmax(a_plus, axis=1)
    rows = np.arange(n)
    lo = a_minus[rows, j_lo]
    hi = a_plus[rows, j_hi]
    refine_lo = np.isfinite(lo) & problem.window_active
    refine_hi = np.isfinite(hi) & problem.window_active
    if problem.n_samples >= 3 and (refine_lo.any() or refine_hi.any()):
        idx = np.concatenate([rows, rows])
        tt = np.concatenate([problem.tau, problem.tau])
        # minimise a- and -a+ in one vectorised pass
        ff = np.concatenate([a_minus, -a_plus])
        jj = np.concatenate([j_lo, j_hi])

        def fun(tau: FloatArray) -> FloatArray:
            dy0, d, w = problem.lateral_terms(idx, tau)
            am, ap = _root_values(dy0, d, w, np.ones_like(dy0, dtype=bool))
            return np.concatenate([am[:n], -ap[n:]])

        refined = _refine_min(fun, tt, ff, jj)
        lo = np.where(refine_lo, np.minimum(lo, refined[:n]), lo)
        hi = np.where(refine_hi, np.maximum(hi, -refined[n:]), hi)
    lo = np.where(problem.window_active, lo, np.inf)
    hi = np.where(problem.window_active, hi, -np.inf)
    return lo, hi


# ---------------------------------------------------------------------------- steering
def steering_intervals(problem: TrajectoryProblem) -> tuple[FloatArray, FloatArray]:
    """Forbidden open intervals of ``alpha`` from the steering samples (exact per sample).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), shape (2 k,)
        Left and right ends; empty intervals have ``left >= right``.
    """
    k = problem.n_steer
    b1 = np.tile(problem.slope_base, 2)
    d1 = np.tile(problem.slope_dir, 2)
    sig = np.repeat([1.0, -1.0], k)
    b2 = sig * np.tile(problem.curv_base, 2)  # sigma F'' = b2 + d2 alpha
    d2 = sig * np.tile(problem.curv_dir, 2)
    kk = np.tile(problem.steer_bound, 2)

    def phi(x: FloatArray) -> FloatArray:
        u = b1 + d1 * x
        return kk * (1.0 + u * u) ** 1.5 - (b2 + d2 * x)

    def dphi(x: FloatArray) -> FloatArray:
        u = b1 + d1 * x
        return 3.0 * kk * u * np.sqrt(1.0 + u * u) * d1 - d2

    left = np.full(2 * k, np.inf)
    right = np.full(2 * k, -np.inf)
    lin = d1 == 0.0
    # ---- linear case (d1 = 0): phi = c - d2 alpha, forbidden where phi < 0 (a ray or all)
    if lin.any():
        c = kk * (1.0 + b1 * b1) ** 1.5 - b2
        with np.errstate(divide="ignore", invalid="ignore"):
            root = c / d2
        ray_up = lin & (d2 > 0.0)  # phi < 0  <=>  alpha > root
        ray_dn = lin & (d2 < 0.0)
        const_bad = lin & (d2 == 0.0) & (c < 0.0)
        left = np.where(ray_up, root, left)
        right = np.where(ray_up, np.inf, right)
        left = np.where(ray_dn, -np.inf, left)
        right = np.where(ray_dn, root, right)
        left = np.where(const_bad, -np.inf, left)
        right = np.where(const_bad, np.inf, right)
    gen = ~lin
    if gen.any():
        with np.errstate(divide="ignore", invalid="ignore"):
            # minimiser of the convex phi: 3 k u sqrt(1 + u^2) = d2 / d1
            q = d2 / (3.0 * kk * d1)
            u2 = 0.5 * (np.sqrt(1.0 + 4.0 * q * q) - 1.0)
            u_min = np.sign(q) * np.sqrt(u2)
            x_min = (u_min - b1) / d1
            exists = gen & (phi(x_min) < 0.0)
            # roots of the Bernoulli minorant psi = A x^2 + B x + C <= phi
            qa = 1.5 * kk * d1 * d1
            qb = 3.0 * kk * b1 * d1 - d2
            qc = kk * (1.0 + 1.5 * b1 * b1) - b2
            disc = np.maximum(qb * qb - 4.0 * qa * qc, 0.0)
            qq = -0.5 * (qb + np.copysign(np.sqrt(disc), qb))
            r1, r2 = qq / qa, qc / qq
            xl = np.minimum(np.minimum(r1, r2), x_min)
            xr = np.maximum(np.maximum(r1, r2), x_min)
            for _ in range(_NEWTON_STEPS):
                xl = xl - phi(xl) / dphi(xl)
                xr = xr - phi(xr) / dphi(xr)
        left = np.where(exists, xl, left)
        right = np.where(exists, xr, right)
    return left, right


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
        start = time.perf_counter()
        obs_lo, obs_hi = obstacle_intervals(problem)
        st_lo, st_hi = steering_intervals(problem)
        h_lo, h_hi = heading_range(problem)
        lo, hi = merge_intervals(
            np.concatenate([obs_lo, st_lo, [-np.inf, h_hi]]),
            np.concatenate([obs_hi, st_hi, [h_lo, np.inf]]),
        )
        alpha, side = nearest_feasible(lo, hi, problem.alpha_star, opts["prefer"] or "low")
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
