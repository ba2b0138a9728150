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
* the chart guard ``|F'| <= heading_bound`` at the same samples;
* the **exact steering-rate constraint** ``-r_j <= u2 <= r_j`` at the rate samples (when the
  vehicle has a rate limit), ``u2 = l v1 [F3 S - 3 F1 F2^2] sqrt(S) / (S^3 + l^2 F2^2)``,
  ``S = 1 + F1^2``, ``F1..F3`` affine in ``alpha`` (the problem's ``rate_*`` pieces).

**Free coefficients.** For ``p > 1`` the variable is ``x`` in ``R^p`` with
``alpha = T x``, ``T = sigma L^{-T}`` (``Q = L L^T``, Cholesky; ``sigma`` the ``p = 1`` scale
times ``sqrt(Q_00)``), so that the index is ``sigma^2 |x|^2`` plus a linear term, well
conditioned whatever ``p``; every clearance sample is ``(e0 + E alpha)^2 - w^2 >= 0`` (rows
divided by their size), the steering and heading rows take ``F' = b1 + D1 alpha``,
``F'' = b2 + D2 alpha``. For ``p = 1`` without rate rows the NLP is exactly the one above.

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
        self._cache: dict[tuple[Any, ...], Any] = {}

    def is_available(self) -> bool:
        """Whether casadi can be imported."""
        return modules_available(self.required_modules)

    # ------------------------------------------------------------------ backend
    def _build(
        self,
        shape: tuple[int, int, int],
        max_iter: int,
        tol: float,
        p: int = 1,
        n_rate: int = 0,
    ):
        import casadi as ca

        n_obs, n_samp, n_steer = shape
        rows = n_obs * n_samp
        if p == 1:
            x = ca.SX.sym("x")
            n_head = 3 + 3 * rows
        else:
            x = ca.SX.sym("x", p)
            n_head = 1 + p + (2 + p) * rows
        n_par = n_head + (2 + 2 * p) * n_steer + (2 + (3 + 3 * p) * n_rate if n_rate else 0)
        par = ca.SX.sym("p", n_par)
        if p == 1:
            scale, q2, q1 = par[0], par[1], par[2]
            g2 = par[3 : 3 + rows]
            g1 = par[3 + rows : 3 + 2 * rows]
            g0 = par[3 + 2 * rows : 3 + 3 * rows]
            alpha = scale * x
            objective = q2 * alpha**2 + q1 * alpha
            clearance = g2 * x**2 + g1 * x + g0  # rows pre-scaled to x, >= 0
        else:
            # every linear piece arrives pre-multiplied by T (alpha = T x, see _scale), so the
            # graph works in x directly: the index is s2 |x|^2 + cq.x
            s2 = par[0]
            cq = par[1 : 1 + p]
            off = 1 + p
            e0 = par[off : off + rows]
            off += rows
            e_mat = ca.reshape(par[off : off + p * rows], rows, p)
            off += p * rows
            w2 = par[off : off + rows]
            alpha = x
            objective = s2 * ca.dot(x, x) + ca.dot(cq, x)
            lat = e0 + ca.mtimes(e_mat, x)  # rows pre-scaled: (e / n)^2 - (w / n)^2
            clearance = lat**2 - w2
        off = n_head
        b1 = par[off : off + n_steer]
        d1 = ca.reshape(par[off + n_steer : off + n_steer + p * n_steer], n_steer, p)
        off += n_steer + p * n_steer
        b2 = par[off : off + n_steer]
        d2 = ca.reshape(par[off + n_steer : off + n_steer + p * n_steer], n_steer, p)
        off += n_steer + p * n_steer
        if p == 1:
            slope = b1 + d1 * alpha
            curv = b2 + d2 * alpha
        else:
            slope = b1 + ca.mtimes(d1, alpha)
            curv = b2 + ca.mtimes(d2, alpha)
        parts = [
            clearance,
            curv / (1.0 + slope**2) ** 1.5,  # tan(phi) / l, in [-k, k]
            slope,  # tan(theta), in [-heading_bound, heading_bound]
        ]
        if n_rate:
            lv1, l2 = par[off], par[off + 1]  # l v1 and l^2
            off += 2
            f = []
            for _ in range(3):
                base = par[off : off + n_rate]
                dirs = ca.reshape(par[off + n_rate : off + n_rate + p * n_rate], n_rate, p)
                off += n_rate + p * n_rate
                f.append(base + (dirs * alpha if p == 1 else ca.mtimes(dirs, alpha)))
            f1, f2, f3 = f
            ss = 1.0 + f1**2
            parts.append(lv1 * (f3 * ss - 3.0 * f1 * f2**2) * ca.sqrt(ss) / (ss**3 + l2 * f2**2))
        g = ca.vertcat(*parts)
        nlp = {"x": x, "p": par, "f": objective, "g": g}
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
                # MUMPS fill-reducing ordering: AMD (0) instead of the automatic choice (7). The
                # KKT matrix is p dense columns against ~10^3 constraint rows; measured
                # interleaved in one process on 80 bench re-plans (5 x 200): the same iterates
                # (answers equal to 1e-13), p = 3 solves 0.52x the time (median per-problem
                # ratio), p = 1 0.99x.
                "mumps_pivot_order": 0,
            },
        }
        return ca.nlpsol("a6_ipopt", "ipopt", nlp, opts)  # type: ignore[arg-type]  # casadi stubs

    # ------------------------------------------------------------------ translation
    @staticmethod
    def _data(problem: TrajectoryProblem, scale: Any):
        p = problem.free_coefficients
        if p == 1:
            g2 = problem.g2.ravel() * scale * scale
            g1 = problem.g1.ravel() * scale
            g0 = problem.g0.ravel()
            norm = np.maximum(np.maximum(np.abs(g2), np.abs(g1)), np.maximum(np.abs(g0), 1e-300))
            head = [[scale, problem.q2, problem.q1], g2 / norm, g1 / norm, g0 / norm]
            n_clear = g0.size
        else:
            t_mat = scale  # alpha = T x: every direction is passed as (direction @ T)
            e0 = problem.lateral0.reshape(-1)
            e_mat = problem.lateral1.reshape(-1, p)
            w = problem.half_width.reshape(-1)
            free = np.all(e_mat == 0.0, axis=1)  # alpha-independent rows: the stored g0
            e_t = e_mat @ t_mat
            size = np.maximum(np.maximum(np.abs(e0), w), np.max(np.abs(e_t), axis=1))
            size = np.where(free, 1.0, np.maximum(size, 1e-150))
            # a free row's value is its g0 (graze rule): e0 = 0, w2 = -g0 (scaled)
            g0n = problem.g0.reshape(-1)
            gmax = np.maximum(np.abs(g0n), 1e-300)
            e0s = np.where(free, 0.0, e0 / size)
            w2s = np.where(free, -g0n / gmax, (w / size) ** 2)
            e_s = np.where(free[:, None], 0.0, e_t / size[:, None])
            q_mat = np.asarray(problem.q_matrix)
            head = [
                [float(t_mat[:, 0] @ q_mat @ t_mat[:, 0])],  # sigma^2 (T^T Q T = sigma^2 I)
                t_mat.T @ np.asarray(problem.q_vector),
                e0s,
                e_s.T.ravel(),  # casadi reshapes column-major
                w2s,
            ]
            n_clear = e0.size
        t_dirs = (lambda d: d) if p == 1 else (lambda d: d @ scale)
        steer = [
            problem.slope_base,
            t_dirs(problem.slope_dirs).T.ravel(),
            problem.curv_base,
            t_dirs(problem.curv_dirs).T.ravel(),
        ]
        rate: list[Any] = []
        if problem.n_rate:
            veh = problem.vehicle
            rate = [[veh.wheelbase * problem.v1, veh.wheelbase**2]]
            dirs = problem.rate_dirs()
            for base, dirn in zip(
                (problem.rate_slope_base, problem.rate_curv_base, problem.rate_jerk_base),
                dirs,
                strict=True,
            ):
                rate += [base, t_dirs(dirn).T.ravel()]
        params = np.concatenate([np.asarray(v, dtype=float).ravel() for v in head + steer + rate])
        k = problem.steer_bound
        hb = np.full(problem.n_steer, problem.heading_bound)
        lower = [np.zeros(n_clear), -k, -hb]
        upper = [np.full(n_clear, np.inf), k, hb]
        if problem.n_rate:
            lower.append(-problem.rate_limit)
            upper.append(problem.rate_limit)
        return params, np.concatenate(lower), np.concatenate(upper)

    @staticmethod
    def _scale(problem: TrajectoryProblem) -> Any:
        # |d| <= 1/64: alpha of 64 m moves the middle of the path by 1 m
        rho = float(np.max(problem.margin)) if problem.n_obstacles else 1.0
        scale = 64.0 * max(1.0, rho) + abs(problem.alpha_star)
        if problem.free_coefficients == 1:
            return scale
        # alpha = T x with T = sigma L^-T (Q = L L^T): the index is sigma^2 |x|^2 + linear
        q_mat = np.asarray(problem.q_matrix)
        chol = np.linalg.cholesky(q_mat)
        sigma = scale * math.sqrt(q_mat[0, 0])
        return sigma * np.linalg.inv(chol).T

    def _run(self, solver, problem, params, lbg, ubg, scale, start_alpha, rtol):
        vector = problem.free_coefficients > 1
        x0 = np.linalg.solve(scale, start_alpha) if vector else start_alpha / scale
        try:
            out = solver(x0=x0, p=params, lbg=lbg, ubg=ubg)
            stats = solver.stats()
        except RuntimeError as exc:  # CasADi evaluation / plugin failure
            return SolverStatus.ERROR, None, 0, f"casadi: {exc}", "RuntimeError"
        native = str(stats.get("return_status", "unknown"))
        status = _STATUS_MAP.get(native, SolverStatus.ERROR)
        iters = int(stats.get("iter_count", 0))
        if vector:
            alpha = scale @ np.asarray(out["x"], dtype=float).ravel()
            finite_x = bool(np.all(np.isfinite(alpha)))
        else:
            alpha = float(out["x"]) * scale
            finite_x = math.isfinite(alpha)
        message = native
        if not finite_x:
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
        p, n_rate = problem.free_coefficients, problem.n_rate
        key: tuple[Any, ...] = (problem.shape, int(opts["max_iter"]), float(opts["tol"]))
        if p > 1 or n_rate:
            key = (*key, p, n_rate)
        build_time = 0.0
        solver = self._cache.get(key)
        if solver is None:
            solver = self._build(problem.shape, opts["max_iter"], opts["tol"], p, n_rate)
            self._cache[key] = solver
            build_time = time.perf_counter() - t0
        t1 = time.perf_counter()
        scale = self._scale(problem)
        params, lbg, ubg = self._data(problem, scale)
        warm = opts["warm_a6"]
        warm_vec = opts["warm_alpha"]
        nudge = -1.0 if (opts["prefer"] or "low") == "low" else 1.0
        starts: list[Any]
        if p == 1:
            if warm_vec is not None:
                first = float(problem.coefficient_vector(warm_vec)[0])
            elif warm is None:
                # alpha_star nudged towards the preferred side: at a symmetric configuration
                # (obstacle centred on the alpha_star path) every constraint gradient vanishes
                # at alpha_star itself and IPOPT cannot leave it.
                first = problem.alpha_star + nudge * _NUDGE * scale
            else:
                first = problem.alpha_from_a6(warm)
            starts = [first]
            if opts["multistart"]:
                starts += _interval_starts(problem)
        else:
            if warm_vec is not None:
                first_v = problem.coefficient_vector(warm_vec)
            else:  # coef_star, the first coefficient nudged (see p = 1)
                first_v = np.array(problem.coef_star, dtype=float)
                first_v[0] += nudge * _NUDGE * float(np.abs(scale[:, 0]).max())
            starts = [first_v]
            if opts["multistart"]:
                for a0 in _interval_starts(problem):
                    v = np.array(problem.coef_star, dtype=float)
                    v[0] = a0
                    starts.append(v)
        runs = []
        for a0 in starts:
            status, alpha, iters, message, native = self._run(
                solver, problem, params, lbg, ubg, scale, a0, opts["feasibility_rtol"]
            )
            obj = None if alpha is None else problem.objective(alpha)
            if alpha is not None and np.ndim(alpha):
                alpha = alpha.tolist()
            runs.append(
                {
                    "start": a0 if np.ndim(a0) == 0 else [float(v) for v in a0],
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
                "alpha_reported": best["alpha"]
                if np.ndim(best["alpha"]) == 0
                else [float(v) for v in best["alpha"]],
                "runs": runs if opts["multistart"] else [],
            },
        )


def _interval_starts(problem: TrajectoryProblem) -> list[float]:
    """One start just outside each end of every obstacle's sampled forbidden interval (of the
    first coefficient)."""
    mag = -problem.lateral_dirs[..., 0]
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
