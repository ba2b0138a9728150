"""``ipopt``: the same sampled problem as a smooth NLP in ``alpha``, solved by CasADi + IPOPT.

Translation of the :class:`~coverage_opt.trajectory.problem.TrajectoryProblem` (no constraint
of its own):

* variable ``x`` with ``alpha = scale * x`` (``scale`` keeps ``x`` of order one);
* objective ``q2 alpha^2 + q1 alpha`` (``q0`` added back afterwards);
* every clearance sample ``g2 alpha^2 + g1 alpha + g0 >= 0`` (rows divided by their size);
  inactive rows are the neutral ``(0, 0, 1)``;
* the **exact steering constraint** through the chained map,
  ``-k_j <= F''/(1 + F'^2)^(3/2) <= k_j`` (``tan phi = l z2 cos^3 theta``, ``z2 = F''``,
  ``tan theta = F'``), at the steering samples;
* the chart guard ``|F'| <= heading_bound`` at the same samples.

The ``nlpsol`` object is built **once per problem shape** ``(n_obstacles, n_samples, n_steer)``
with all the data as parameters, cached on the solver instance and reused across re-plans
(``build_time_s`` is nonzero only on the call that built it). Warm start: ``warm_a6`` (the
previous plan's ``a6``, see :mod:`.base`), else ``alpha_star`` nudged by ``1e-6 * scale``
towards the preferred side (option ``prefer``; at a symmetric configuration every constraint
gradient vanishes at ``alpha_star`` itself). IPOPT's ``return_status`` is
mapped through :data:`_STATUS_MAP`; CasADi ``RuntimeError`` becomes ``ERROR``. IPOPT output is
silenced.

A converged IPOPT point is only a *local* optimum (the clearance set is a union of intervals),
so success is reported as ``FEASIBLE``. After a reported success the sampled constraints are
re-evaluated; a violation downgrades the status to ``INACCURATE``. Option ``multistart``: one
start just outside each end of every obstacle's sampled forbidden interval (plus the default
start); the best locally optimal answer is returned and every run is listed in
``details["runs"]``.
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

__all__ = ["IpoptSolver"]

_STATUS_MAP: dict[str, SolverStatus] = {
    "Solve_Succeeded": SolverStatus.FEASIBLE,
    "Feasible_Point_Found": SolverStatus.FEASIBLE,
    "Solved_To_Acceptable_Level": SolverStatus.INACCURATE,
    "Search_Direction_Becomes_Too_Small": SolverStatus.INACCURATE,
    "Infeasible_Problem_Detected": SolverStatus.INFEASIBLE,
    "Maximum_Iterations_Exceeded": SolverStatus.LIMIT,
    "Maximum_CpuTime_Exceeded": SolverStatus.LIMIT,
    "Maximum_WallTime_Exceeded": SolverStatus.LIMIT,
    "Restoration_Failed": SolverStatus.ERROR,
    "Diverging_Iterates": SolverStatus.ERROR,
    "User_Requested_Stop": SolverStatus.ERROR,
    "Error_In_Step_Computation": SolverStatus.ERROR,
    "Not_Enough_Degrees_Of_Freedom": SolverStatus.ERROR,
    "Invalid_Problem_Definition": SolverStatus.ERROR,
    "Invalid_Option": SolverStatus.ERROR,
    "Invalid_Number_Detected": SolverStatus.ERROR,
    "Unrecoverable_Exception": SolverStatus.ERROR,
    "NonIpopt_Exception_Thrown": SolverStatus.ERROR,
    "Insufficient_Memory": SolverStatus.ERROR,
    "Internal_Error": SolverStatus.ERROR,
}
"""IPOPT ``return_status`` -> :class:`SolverStatus` (unknown strings map to ``ERROR``)."""

_NUDGE = 1e-6

_RANK = {
    SolverStatus.OPTIMAL: 0,
    SolverStatus.FEASIBLE: 0,
    SolverStatus.INACCURATE: 1,
    SolverStatus.LIMIT: 2,
    SolverStatus.INFEASIBLE: 3,
    SolverStatus.ERROR: 4,
}


class IpoptSolver:
    """CasADi ``nlpsol`` + IPOPT adapter (see the module docstring)."""

    name = "ipopt"
    exact = False
    handles_moving_obstacles = True
    has_lower_bound = False
    required_modules: tuple[str, ...] = ("casadi",)
    default_options: Mapping[str, Any] = {
        **COMMON_OPTIONS,
        "multistart": False,
        "max_iter": 200,
        "tol": 1e-9,
        "feasibility_rtol": 1e-7,
    }

    def __init__(self) -> None:
        self._cache: dict[tuple[int, int, int], Any] = {}

    def is_available(self) -> bool:
        """Whether casadi can be imported."""
        return modules_available(self.required_modules)

    # ------------------------------------------------------------------ backend
    def _build(self, shape: tuple[int, int, int], max_iter: int, tol: float):
        import casadi as ca

        n_obs, n_samp, n_steer = shape
        rows = n_obs * n_samp
        x = ca.SX.sym("x")
        p = ca.SX.sym("p", 3 + 3 * rows + 4 * n_steer)
        scale, q2, q1 = p[0], p[1], p[2]
        g2 = p[3 : 3 + rows]
        g1 = p[3 + rows : 3 + 2 * rows]
        g0 = p[3 + 2 * rows : 3 + 3 * rows]
        off = 3 + 3 * rows
        b1 = p[off : off + n_steer]
        d1 = p[off + n_steer : off + 2 * n_steer]
        b2 = p[off + 2 * n_steer : off + 3 * n_steer]
        d2 = p[off + 3 * n_steer : off + 4 * n_steer]
        alpha = scale * x
        slope = b1 + d1 * alpha
        curv = b2 + d2 * alpha
        g = ca.vertcat(
            g2 * x**2 + g1 * x + g0,  # clearance (rows pre-scaled to x), >= 0
            curv / (1.0 + slope**2) ** 1.5,  # tan(phi) / l, in [-k, k]
            slope,  # tan(theta), in [-heading_bound, heading_bound]
        )
        nlp = {"x": x, "p": p, "f": q2 * alpha**2 + q1 * alpha, "g": g}
        opts = {
            "print_time": False,
            "verbose": False,
            "error_on_fail": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "max_iter": int(max_iter),
                "tol": float(tol),
                "constr_viol_tol": 1e-10,
                "hessian_approximation": "exact",
                # adaptive barrier update: 2-5x fewer iterations than monotone on these
                # problems (measured on the contract problems)
                "mu_strategy": "adaptive",
            },
        }
        return ca.nlpsol("a6_ipopt", "ipopt", nlp, opts)  # type: ignore[arg-type]  # casadi stubs

    # ------------------------------------------------------------------ translation
    @staticmethod
    def _data(problem: TrajectoryProblem, scale: float):
        g2 = problem.g2.ravel() * scale * scale
        g1 = problem.g1.ravel() * scale
        g0 = problem.g0.ravel()
        norm = np.maximum(np.maximum(np.abs(g2), np.abs(g1)), np.maximum(np.abs(g0), 1e-300))
        params = np.concatenate(
            [
                [scale, problem.q2, problem.q1],
                g2 / norm,
                g1 / norm,
                g0 / norm,
                problem.slope_base,
                problem.slope_dir,
                problem.curv_base,
                problem.curv_dir,
            ]
        )
        k = problem.steer_bound
        hb = np.full(problem.n_steer, problem.heading_bound)
        lbg = np.concatenate([np.zeros(g0.size), -k, -hb])
        ubg = np.concatenate([np.full(g0.size, np.inf), k, hb])
        return params, lbg, ubg

    @staticmethod
    def _scale(problem: TrajectoryProblem) -> float:
        # |d| <= 1/64: alpha of 64 m moves the middle of the path by 1 m
        rho = float(np.max(problem.margin)) if problem.n_obstacles else 1.0
        return 64.0 * max(1.0, rho) + abs(problem.alpha_star)

    def _run(self, solver, problem, params, lbg, ubg, scale, start_alpha, rtol):
        try:
            out = solver(x0=start_alpha / scale, p=params, lbg=lbg, ubg=ubg)
            stats = solver.stats()
        except RuntimeError as exc:  # CasADi evaluation / plugin failure
            return SolverStatus.ERROR, None, 0, f"casadi: {exc}", "RuntimeError"
        native = str(stats.get("return_status", "unknown"))
        status = _STATUS_MAP.get(native, SolverStatus.ERROR)
        iters = int(stats.get("iter_count", 0))
        alpha = float(out["x"]) * scale
        message = native
        if not math.isfinite(alpha):
            return SolverStatus.ERROR, None, iters, f"{native}: non-finite x", native
        if status.ok and not problem.is_sample_feasible(alpha, rtol=rtol):
            status = SolverStatus.INACCURATE
            message = f"{native}, but the sampled constraints are violated beyond rtol={rtol}"
        elif status.ok:
            message = f"{native} (local optimum)"
        return status, alpha, iters, message, native

    def solve(
        self, problem: TrajectoryProblem, *, options: Mapping[str, Any] | None = None
    ) -> SolverResult:
        """Solve the sampled NLP; never raises for infeasibility or IPOPT failure."""
        opts = check_options(self.name, self.default_options, options)
        t0 = time.perf_counter()
        key = (problem.shape, int(opts["max_iter"]), float(opts["tol"]))
        build_time = 0.0
        solver = self._cache.get(key)  # type: ignore[arg-type]
        if solver is None:
            solver = self._build(problem.shape, opts["max_iter"], opts["tol"])
            self._cache[key] = solver  # type: ignore[index]
            build_time = time.perf_counter() - t0
        t1 = time.perf_counter()
        scale = self._scale(problem)
        params, lbg, ubg = self._data(problem, scale)
        warm = opts["warm_a6"]
        if warm is None:
            # alpha_star nudged towards the preferred side: at a symmetric configuration
            # (obstacle centred on the alpha_star path) every constraint gradient vanishes at
            # alpha_star itself and IPOPT cannot leave it.
            nudge = -1.0 if (opts["prefer"] or "low") == "low" else 1.0
            first = problem.alpha_star + nudge * _NUDGE * scale
        else:
            first = problem.alpha_from_a6(warm)
        starts = [first]
        if opts["multistart"]:
            starts += _interval_starts(problem)
        runs = []
        for a0 in starts:
            status, alpha, iters, message, native = self._run(
                solver, problem, params, lbg, ubg, scale, a0, opts["feasibility_rtol"]
            )
            obj = None if alpha is None else problem.objective(alpha)
            runs.append(
                {
                    "start": a0,
                    "status": status.value,
                    "native": native,
                    "alpha": alpha,
                    "objective": obj,
                    "iterations": iters,
                    "message": message,
                    "_status": status,
                }
            )
        best = min(
            runs,
            key=lambda r: (
                _RANK[r["_status"]],
                math.inf if r["objective"] is None else r["objective"],
            ),
        )
        elapsed = time.perf_counter() - t1
        for r in runs:
            r.pop("_status")
        status = SolverStatus(best["status"])
        alpha = best["alpha"] if status is not SolverStatus.ERROR else None
        if status is SolverStatus.INFEASIBLE:
            alpha = None
        return make_result(
            problem,
            self.name,
            status,
            alpha,
            solve_time_s=elapsed,
            build_time_s=build_time,
            iterations=sum(r["iterations"] for r in runs),
            message=best["message"]
            + (" (locally infeasible, not a proof)" if status is SolverStatus.INFEASIBLE else ""),
            details={
                "native_status": best["native"],
                "start_alpha": best["start"],
                "alpha_reported": best["alpha"],
                "runs": runs if opts["multistart"] else [],
            },
        )


def _interval_starts(problem: TrajectoryProblem) -> list[float]:
    """One start just outside each end of every obstacle's sampled forbidden interval."""
    mag = -problem.lateral1
    ok = problem.active & (mag > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        am = np.where(ok, (problem.lateral0 - problem.half_width) / mag, np.inf)
        ap = np.where(ok, (problem.lateral0 + problem.half_width) / mag, -np.inf)
    starts: list[float] = []
    for lo, hi in zip(am.min(axis=1), ap.max(axis=1), strict=True):
        for value, sign in ((lo, -1.0), (hi, 1.0)):
            if math.isfinite(value):
                starts.append(float(value + sign * 1e-3 * max(1.0, abs(value))))
    return starts
