"""``socp``: a convex relaxation (lower bound) and a convex restriction (feasible answer).

Both are cvxpy problems solved by Clarabel, written with cvxpy ``Parameter`` objects so that
they are DPP: each is canonicalised **once per problem shape** and re-solved with new parameter
values at every re-plan (inactive obstacle rows keep the shape fixed). The variable is
``x = alpha / scale``.

**(a) Relaxation.** Lift ``t >= x^2`` (a second-order cone). Every clearance sample
``g2 alpha^2 + g1 alpha + g0 >= 0`` becomes linear in ``(x, t)`` (``g2 >= 0``, so the lifted set
contains the true one), the heading guard is linear already, the index becomes
``q2 scale^2 t + q1 scale x + q0``. The steering constraint is *dropped*: its feasible set in
``alpha`` is not convex (nor is any useful convex superset available), and dropping a
constraint keeps a relaxation. The optimum is a **lower bound** on the optimal index over the
sampled problem; its ``alpha`` (``details["relaxation_alpha"]``) may be infeasible.

**(b) Restriction.** For each obstacle pick the side the relaxation indicates. If the relaxation
is tight (``t = x^2``: its ``alpha_r`` is a real member), that is the sign of the lateral offset
``Dy0 + alpha_r d`` at the window sample of largest half chord ``w`` (the x-wise closest
approach). If it is not tight, ``alpha_r`` is not meaningful (e.g. a symmetric obstacle: every
``x`` with ``x^2 <= t`` is optimal), and the side is the one of ``alpha_star`` relative to the
middle of the obstacle's sampled forbidden interval. Exact ties go to option ``prefer``
(default ``"low"``, the +y side). Each
clearance sample then becomes the half-space ``e >= w`` or ``e <= -w`` (linear in ``alpha``);
the steering constraint is replaced by its tangent (inner) linearisation at a point ``u0 = F'``:
``k (1 + u^2)^(3/2) >= k [(1 + u0^2)^(3/2) + 3 u0 sqrt(1 + u0^2)(u - u0)] >= |F''|``.
Both are restrictions, so the convex QP's optimum is **feasible** for the sampled problem and an
upper bound. Linearisation points, tried in order until the restriction is feasible: the warm
start (previous plan's ``a6``, if given), the relaxation's ``alpha``, ``alpha_star``; then the
relaxation sides are flipped one obstacle at a time. While steering rows are active, up to three
convex-concave steps re-linearise at the answer (each keeps it feasible, so the index never
increases). If every attempt fails the status is ``INFEASIBLE`` with
``details["proven"] = False``.

Reported: ``alpha`` of the restriction, ``objective`` (upper bound), ``lower_bound``
(relaxation), ``details["gap"]``. Status ``OPTIMAL`` when the gap closes
(``<= 1e-7 * max(1, |objective|)``), else ``FEASIBLE``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers.base import (
    COMMON_OPTIONS,
    check_options,
    make_result,
    modules_available,
)
from coverage_opt.types import FloatArray

__all__ = ["SocpSolver"]

_STATUS_MAP: dict[str, SolverStatus] = {
    "optimal": SolverStatus.OPTIMAL,
    "optimal_inaccurate": SolverStatus.INACCURATE,
    "infeasible": SolverStatus.INFEASIBLE,
    "infeasible_inaccurate": SolverStatus.INFEASIBLE,
    "unbounded": SolverStatus.ERROR,
    "unbounded_inaccurate": SolverStatus.ERROR,
    "user_limit": SolverStatus.LIMIT,
    "infeasible_or_unbounded": SolverStatus.INFEASIBLE,
}
"""cvxpy ``problem.status`` -> :class:`SolverStatus` (unknown strings map to ``ERROR``)."""

_GAP_RTOL = 1e-7
_CCP_STEPS = 3


def _normalise(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    norm = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-300)
    return a / norm, b / norm


class _Compiled:
    """The two DPP problems of one shape."""

    def __init__(self, rows: int, n_lin: int, n_steer: int) -> None:
        import cvxpy as cp

        self.x = cp.Variable(name="x")
        self.t = cp.Variable(name="t")
        self.q2 = cp.Parameter(nonneg=True, name="q2")
        self.q1 = cp.Parameter(name="q1")
        self.g2 = cp.Parameter(rows, name="g2")
        self.g1 = cp.Parameter(rows, name="g1")
        self.g0 = cp.Parameter(rows, name="g0")
        self.ha = cp.Parameter(n_lin, name="ha")
        self.hb = cp.Parameter(n_lin, name="hb")
        relax_cons = [
            cp.square(self.x) <= self.t,
            cp.multiply(self.g2, self.t) + cp.multiply(self.g1, self.x) + self.g0 >= 0,
            cp.multiply(self.ha, self.x) <= self.hb,
        ]
        self.relax = cp.Problem(cp.Minimize(self.q2 * self.t + self.q1 * self.x), relax_cons)
        n_rows = rows + 2 * n_steer + n_lin
        self.y = cp.Variable(name="y")
        self.ra = cp.Parameter(n_rows, name="ra")
        self.rb = cp.Parameter(n_rows, name="rb")
        self.restrict = cp.Problem(
            cp.Minimize(self.q2 * cp.square(self.y) + self.q1 * self.y),
            [cp.multiply(self.ra, self.y) <= self.rb],
        )


class SocpSolver:
    """cvxpy + Clarabel relaxation/restriction adapter (see the module docstring)."""

    name = "socp"
    exact = False
    handles_moving_obstacles = True
    has_lower_bound = True
    required_modules: tuple[str, ...] = ("cvxpy", "clarabel")
    default_options: Mapping[str, Any] = {**COMMON_OPTIONS, "flip_sides": True}

    def __init__(self) -> None:
        self._cache: dict[tuple[int, int, int], _Compiled] = {}

    def is_available(self) -> bool:
        """Whether cvxpy and clarabel can be found."""
        return modules_available(self.required_modules)

    # ------------------------------------------------------------------ backend calls
    @staticmethod
    def _solve(prob) -> tuple[SolverStatus, str, int]:
        import cvxpy as cp

        try:
            prob.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as exc:
            return SolverStatus.ERROR, f"cvxpy SolverError: {exc}", 0
        native = str(prob.status)
        stats = prob.solver_stats
        iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else 0
        return _STATUS_MAP.get(native, SolverStatus.ERROR), native, iters

    # ------------------------------------------------------------------ translation
    @staticmethod
    def _scale(problem: TrajectoryProblem) -> float:
        rho = float(np.max(problem.margin)) if problem.n_obstacles else 1.0
        return 64.0 * max(1.0, rho) + abs(problem.alpha_star)

    @staticmethod
    def _heading_rows(problem: TrajectoryProblem, scale: float) -> tuple[FloatArray, FloatArray]:
        d1 = problem.slope_dir * scale
        b1 = problem.slope_base
        hb = problem.heading_bound
        return _normalise(np.concatenate([d1, -d1]), np.concatenate([hb - b1, hb + b1]))

    @staticmethod
    def _steer_rows(
        problem: TrajectoryProblem, scale: float, alpha_lin: float
    ) -> tuple[FloatArray, FloatArray]:
        b1, d1 = problem.slope_base, problem.slope_dir
        b2, d2 = problem.curv_base, problem.curv_dir
        k = problem.steer_bound
        u0 = b1 + d1 * alpha_lin
        root = np.sqrt(1.0 + u0 * u0)
        val = root**3
        slope = 3.0 * u0 * root
        # k [val + slope (b1 + d1 alpha - u0)] >= +-(b2 + d2 alpha)
        rhs = k * (val + slope * (b1 - u0))
        kd = k * slope * d1
        a = np.concatenate([d2 - kd, -d2 - kd]) * scale
        b = np.concatenate([rhs - b2, rhs + b2])
        return _normalise(a, b)

    @staticmethod
    def _side_rows(
        problem: TrajectoryProblem, scale: float, sides: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        sig = sides[:, None]
        a = -sig * problem.lateral1 * scale
        b = sig * problem.lateral0 - problem.half_width
        a = np.where(problem.active, a, 0.0)
        b = np.where(problem.active, b, 1.0)
        return _normalise(a.ravel(), b.ravel())

    @staticmethod
    def _sides(problem: TrajectoryProblem, alpha_r: float, tight: bool, prefer: str) -> FloatArray:
        """+1: pass on the +y side (alpha below the obstacle's interval), -1: the -y side."""
        n = problem.n_obstacles
        if n == 0:
            return np.empty(0)
        default = 1.0 if prefer == "low" else -1.0
        rows = np.arange(n)
        # midpoint rule: alpha_star below the middle of the sampled forbidden interval -> +y
        mag = -problem.lateral1
        ok = problem.active & (mag > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            am = np.where(ok, (problem.lateral0 - problem.half_width) / mag, np.inf)
            ap = np.where(ok, (problem.lateral0 + problem.half_width) / mag, -np.inf)
        lo, hi = am.min(axis=1), ap.max(axis=1)
        with np.errstate(invalid="ignore"):  # inactive rows: inf + -inf
            mid = 0.5 * (lo + hi)
            off = problem.alpha_star - mid
            width = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        mid_side = np.where(np.abs(off) <= 1e-9 * np.maximum(1.0, width), default, -np.sign(off))
        if not tight:
            return mid_side
        # a tight relaxation (t = x^2) is a real point: its lateral offset at the x-wise closest
        # approach says where it passes; ties fall back to the midpoint rule
        j = np.argmax(np.where(problem.active, problem.half_width, -1.0), axis=1)
        e = problem.lateral0[rows, j] + alpha_r * problem.lateral1[rows, j]
        tie = np.abs(e) <= 1e-6 * np.maximum(1e-3, problem.half_width[rows, j])
        return np.where(tie, mid_side, np.sign(e))

    # ------------------------------------------------------------------ solve
    def solve(
        self, problem: TrajectoryProblem, *, options: Mapping[str, Any] | None = None
    ) -> SolverResult:
        """Relaxation (lower bound) then restriction (feasible answer); never raises."""
        opts = check_options(self.name, self.default_options, options)
        prefer = opts["prefer"] or "low"
        t0 = time.perf_counter()
        n_obs, n_samp, n_steer = problem.shape
        rows = n_obs * n_samp
        build_time = 0.0
        comp = self._cache.get(problem.shape)
        if comp is None:
            comp = _Compiled(rows, 2 * n_steer, n_steer)
            self._cache[problem.shape] = comp
            build_time = time.perf_counter() - t0
        t1 = time.perf_counter()
        scale = self._scale(problem)
        iterations = 0

        # ---- (a) relaxation
        g2 = problem.g2.ravel() * scale * scale
        g1 = problem.g1.ravel() * scale
        g0 = problem.g0.ravel()
        norm = np.maximum(np.maximum(np.abs(g2), np.abs(g1)), np.maximum(np.abs(g0), 1e-300))
        comp.q2.value = problem.q2 * scale * scale
        comp.q1.value = problem.q1 * scale
        comp.g2.value = g2 / norm
        comp.g1.value = g1 / norm
        comp.g0.value = g0 / norm
        ha, hb = self._heading_rows(problem, scale)
        comp.ha.value, comp.hb.value = ha, hb
        r_status, r_native, it = self._solve(comp.relax)
        iterations += it
        details: dict[str, Any] = {"relaxation_status": r_native, "proven": True}
        if r_status is not SolverStatus.OPTIMAL:
            elapsed = time.perf_counter() - t1
            status = r_status
            proof = " (the relaxation is infeasible: proof)"
            return make_result(
                problem,
                self.name,
                status,
                None,
                solve_time_s=elapsed,
                build_time_s=build_time,
                iterations=iterations,
                message=f"relaxation: {r_native}"
                + (proof if status is SolverStatus.INFEASIBLE else ""),
                details=details,
            )
        alpha_r = float(comp.x.value) * scale
        x_r, t_r = float(comp.x.value), float(comp.t.value)
        tight = t_r - x_r * x_r <= 1e-6 * max(1.0, t_r)
        lower = float(comp.relax.value) + problem.q0
        details["relaxation_alpha"] = alpha_r
        details["relaxation_tight"] = tight
        details["relaxation_objective"] = lower

        # ---- (b) restriction
        sides = self._sides(problem, alpha_r, tight, prefer)
        lin_points = [(alpha_r, "tangent at relaxation alpha")]
        if opts["warm_a6"] is not None:
            lin_points.insert(0, (problem.alpha_from_a6(opts["warm_a6"]), "tangent at warm start"))
        lin_points.append((problem.alpha_star, "tangent at alpha_star"))
        attempts: list[tuple[FloatArray, float, str]] = [
            (sides, a_lin, f"relaxation sides, {label}") for a_lin, label in lin_points
        ]
        n_primary = len(attempts)
        if opts["flip_sides"]:
            for i in range(n_obs):
                if problem.window_active[i]:
                    flipped = sides.copy()
                    flipped[i] = -flipped[i]
                    attempts.append((flipped, alpha_r, f"side of obstacle {i} flipped"))
        best: tuple[float, FloatArray, str, str] | None = None
        best_alpha = math.nan
        tried = []
        for k_try, (sd, a_lin, label) in enumerate(attempts):
            status, native, alpha, it = self._restrict(comp, problem, scale, sd, a_lin)
            iterations += it
            tried.append({"attempt": label, "status": native})
            if status is SolverStatus.OPTIMAL and alpha is not None:
                obj = problem.objective(alpha)
                if best is None or obj < best[0]:
                    best = (obj, sd, label, native)
                    best_alpha = alpha
                if k_try < n_primary:
                    break  # the relaxation's side choice worked: no flips needed
        details["attempts"] = tried
        if best is None:
            elapsed = time.perf_counter() - t1
            details["proven"] = False
            return make_result(
                problem,
                self.name,
                SolverStatus.INFEASIBLE,
                None,
                lower_bound=lower,
                solve_time_s=elapsed,
                build_time_s=build_time,
                iterations=iterations,
                message="restriction infeasible for every side choice tried (not a proof)",
                details=details,
            )
        # convex-concave steps: re-linearise the steering tangent at the answer (each step
        # keeps the current point feasible, so the index never increases)
        obj, sd, label, native = best
        for _ in range(_CCP_STEPS):
            if not (
                n_steer
                and np.any(problem.steering_values(best_alpha) > -1e-6 * problem.steer_bound)
            ):
                break
            status, native2, alpha2, it = self._restrict(comp, problem, scale, sd, best_alpha)
            iterations += it
            if status is not SolverStatus.OPTIMAL or alpha2 is None:
                break
            obj2 = problem.objective(alpha2)
            if not obj2 < obj - 1e-12 * max(1.0, abs(obj)):
                break
            best_alpha, obj = alpha2, obj2
            label += " + re-linearised"
        elapsed = time.perf_counter() - t1
        gap = obj - lower
        details.update(
            {
                "gap": gap,
                "relative_gap": gap / max(1.0, abs(obj)),
                "sides": sd.tolist(),
                "restriction": label,
            }
        )
        closed = gap <= _GAP_RTOL * max(1.0, abs(obj))
        return make_result(
            problem,
            self.name,
            SolverStatus.OPTIMAL if closed else SolverStatus.FEASIBLE,
            best_alpha,
            lower_bound=lower,
            solve_time_s=elapsed,
            build_time_s=build_time,
            iterations=iterations,
            message=f"restriction ({label}); gap {gap:.3g}",
            details=details,
        )

    def _restrict(self, comp: _Compiled, problem, scale, sides, alpha_lin):
        a_c, b_c = self._side_rows(problem, scale, sides)
        if problem.n_steer:
            a_s, b_s = self._steer_rows(problem, scale, alpha_lin)
        else:
            a_s, b_s = np.empty(0), np.empty(0)
        a_h, b_h = self._heading_rows(problem, scale)
        comp.ra.value = np.concatenate([a_c, a_s, a_h])
        comp.rb.value = np.concatenate([b_c, b_s, b_h])
        status, native, it = self._solve(comp.restrict)
        if status is not SolverStatus.OPTIMAL or comp.y.value is None:
            return status, native, None, it
        alpha = float(comp.y.value) * scale
        if not math.isfinite(alpha):
            return SolverStatus.ERROR, native, None, it
        return status, native, alpha, it
