"""``socp`` for ``p > 1`` free coefficients: a lifted (Shor) relaxation and a convex restriction.

The ``p = 1`` formulation (:mod:`.socp_cvxpy`) lifts ``t >= x^2``; with ``p`` coefficients the
same idea lifts ``Y >= y y^T`` (the ``(p + 1) x (p + 1)`` matrix ``[[Y, y], [y^T, 1]]`` positive
semidefinite; for ``p = 1`` that is exactly ``t >= x^2``). Both problems are DPP cvxpy problems
solved by Clarabel (which handles the PSD cone), canonicalised once per shape and re-solved on a
fresh Clarabel solver per call (see :mod:`.socp_common`).

**Variable.** ``alpha = c + T y`` with ``c = coef_star`` (the unconstrained minimiser) and
``T = sigma L^{-T}`` (``Q = L L^T``): the index is ``J_min + sigma^2 |y|^2`` exactly, measured in
units of ``max(1, |J_min|)``; ``sigma`` makes the heading guard ``|F'| <= hb`` a change of order
one in ``y`` (``sigma = hb / max_j |D1_j L^{-T}|``). Every row is divided by its largest
coefficient.

**(a) Relaxation** (lower bound): clearance samples ``e^2 >= w^2`` with ``e = ec + E y`` become
``ec^2 + 2 ec E.y + <E E^T, Y> >= w^2`` (linear in ``(y, Y)``: the lifted set contains the
true one), the heading guard is linear, the objective ``sigma^2 tr(Y)``; steering angle and
rate are dropped (a relaxation). The bound is the weak-duality bound of its multipliers
(``M = kappa I - sum lam_i G_i`` positive definite: ``-B^T M^{-1} B / 4 - lam.g0 - mu.hb``), not
the interior-point value.

**(b) Restriction** (feasible answer): one side per obstacle (the relaxation's, when it is tight
(``Y ~ y y^T``), at the x-wise closest approach; else the side of ``coef_star``'s first
coefficient relative to the middle of the obstacle's sampled forbidden interval of the first
coefficient), every clearance sample the half-space ``sigma e >= w``; steering the tangent inner
linearisation at a point; heading exact; then convex-concave steps. Linearisation points: the
warm start (``warm_alpha``), the relaxation's ``alpha``, ``coef_star``; then each obstacle's side
flipped in turn. The steering rate is then handled as for ``p = 1``
(:mod:`.rate_scp`: linearised in a trust region, every answer checked exactly). Statuses and
``details`` as in :mod:`.socp_cvxpy`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers.base import make_result
from coverage_opt.trajectory.solvers.rate_scp import sequential_rate
from coverage_opt.trajectory.solvers.socp_common import (
    CCP_STEPS,
    clarabel_solve,
    close_restriction,
    normalise,
    rate_not_met,
)
from coverage_opt.types import FloatArray

__all__ = ["MultiCompiled", "solve_multi"]


class MultiCompiled:
    """The relaxation and the restriction of one shape for ``p`` coefficients (DPP)."""

    def __init__(self, rows: int, n_lin: int, n_steer: int, p: int) -> None:
        import cvxpy as cp

        self.p = p
        self.y = cp.Variable(p, name="y")
        self.big = cp.Variable((p + 1, p + 1), symmetric=True, name="Y1")  # [[Y, y], [y, 1]]
        self.kt = cp.Parameter(nonneg=True, name="kt")
        self.g2 = cp.Parameter((rows, p * p), name="g2")
        self.g1 = cp.Parameter((rows, p), name="g1")
        self.g0 = cp.Parameter(rows, name="g0")
        self.ha = cp.Parameter((n_lin, p), name="ha")
        self.hb = cp.Parameter(n_lin, name="hb")
        ymat = self.big[:p, :p]
        yvec = self.big[:p, p]
        relax_cons = [
            self.big >> 0,
            self.big[p, p] == 1.0,
            self.g2 @ cp.vec(ymat, order="F") + self.g1 @ yvec + self.g0 >= 0,
            self.ha @ yvec <= self.hb,
        ]
        self.relax = cp.Problem(cp.Minimize(self.kt * cp.trace(ymat)), relax_cons)
        self.relax_cons = relax_cons
        self.yvec, self.ymat = yvec, ymat
        n_rows = rows + 2 * n_steer + n_lin
        self.ra = cp.Parameter((n_rows, p), name="ra")
        self.rb = cp.Parameter(n_rows, name="rb")
        self.restrict = cp.Problem(
            cp.Minimize(self.kt * cp.sum_squares(self.y)), [self.ra @ self.y <= self.rb]
        )
        self.kt.value = 1.0
        for par in (self.g2, self.g1, self.ha, self.ra):
            par.value = np.zeros(par.shape)
        for par in (self.g0, self.hb, self.rb):
            par.value = np.ones(par.shape)
        self.relax.get_problem_data(cp.CLARABEL)
        self.restrict.get_problem_data(cp.CLARABEL)


class _VectorQP:
    """``min kt |y|^2`` subject to ``ra y <= rb`` (``n_rows`` rows; the rate phase)."""

    def __init__(self, n_rows: int, p: int) -> None:
        import cvxpy as cp

        self.y = cp.Variable(p, name="y")
        self.kt = cp.Parameter(nonneg=True, name="kt")
        self.ra = cp.Parameter((n_rows, p), name="ra")
        self.rb = cp.Parameter(n_rows, name="rb")
        self.problem = cp.Problem(
            cp.Minimize(self.kt * cp.sum_squares(self.y)), [self.ra @ self.y <= self.rb]
        )
        self.kt.value = 1.0
        self.ra.value, self.rb.value = np.zeros((n_rows, p)), np.ones(n_rows)
        self.problem.get_problem_data(cp.CLARABEL)


def _frame(problem: TrajectoryProblem) -> tuple[FloatArray, FloatArray]:
    """``(c, T)`` of ``alpha = c + T y`` (see the module docstring)."""
    q_mat = np.asarray(problem.q_matrix)
    linv_t = np.linalg.inv(np.linalg.cholesky(q_mat)).T
    reach = np.max(np.linalg.norm(problem.slope_dirs @ linv_t, axis=1)) if problem.n_steer else 0.0
    sigma = problem.heading_bound / reach if reach > 0.0 else 64.0 * math.sqrt(q_mat[0, 0])
    return np.array(problem.coef_star, dtype=float), sigma * linv_t


def _clearance(problem: TrajectoryProblem, c: FloatArray, t_mat: FloatArray):
    """``ec`` (rows,), ``E`` (rows, p), ``w`` (rows,), ``free`` (rows,) in ``y``."""
    p = problem.free_coefficients
    e_mat = problem.lateral1.reshape(-1, p)
    ec = problem.lateral0.reshape(-1) + e_mat @ c
    return ec, e_mat @ t_mat, problem.half_width.reshape(-1), np.all(e_mat == 0.0, axis=1)


def _relax_rows(problem, c, t_mat):
    ec, ey, w, free = _clearance(problem, c, t_mat)
    p = ey.shape[1]
    g2 = np.where(free[:, None], 0.0, (ey[:, :, None] * ey[:, None, :]).reshape(-1, p * p))
    g1 = np.where(free[:, None], 0.0, 2.0 * ec[:, None] * ey)
    g0 = np.where(free, problem.g0.reshape(-1), ec * ec - w * w)
    norm = np.maximum(
        np.maximum(np.max(np.abs(g2), axis=1), np.max(np.abs(g1), axis=1)),
        np.maximum(np.abs(g0), 1e-300),
    )
    return g2 / norm[:, None], g1 / norm[:, None], g0 / norm


def _heading_rows(problem, c, t_mat):
    d1 = problem.slope_dirs
    u_c = problem.slope_base + d1 @ c
    hb = problem.heading_bound
    dy = d1 @ t_mat
    return normalise(np.concatenate([dy, -dy]), np.concatenate([hb - u_c, hb + u_c]))


def _steer_rows(problem, c, t_mat, a_lin):
    d1, d2 = problem.slope_dirs, problem.curv_dirs
    k = problem.steer_bound
    u0 = problem.slope_base + d1 @ a_lin
    root = np.sqrt(1.0 + u0 * u0)
    val, slope = root**3, 3.0 * u0 * root
    u_c = problem.slope_base + d1 @ c
    curv_c = problem.curv_base + d2 @ c
    tangent_c = k * (val + slope * (u_c - u0))
    kd = (k * slope)[:, None] * (d1 @ t_mat)
    d2y = d2 @ t_mat
    a = np.concatenate([d2y - kd, -d2y - kd])
    b = np.concatenate([tangent_c - curv_c, tangent_c + curv_c])
    return normalise(a, b)


def _side_rows(problem, c, t_mat, sides):
    ec, ey, w, free = _clearance(problem, c, t_mat)
    n, m = problem.n_obstacles, problem.n_samples
    sig = np.repeat(sides, m)
    a = -sig[:, None] * ey
    b = sig * ec - w
    a = np.where(free[:, None], 0.0, a)
    b = np.where(free, np.where(problem.g0.reshape(-1) >= 0.0, 1.0, -1.0), b)
    assert a.shape[0] == n * m
    return normalise(a, b)


def _sides(problem, alpha_r, tight, prefer):
    n = problem.n_obstacles
    if n == 0:
        return np.empty(0)
    default = 1.0 if prefer == "low" else -1.0
    d0 = problem.lateral1[..., 0]
    mag = -d0
    ok = problem.active & (mag > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        am = np.where(ok, (problem.lateral0 - problem.half_width) / mag, np.inf)
        ap = np.where(ok, (problem.lateral0 + problem.half_width) / mag, -np.inf)
        lo, hi = am.min(axis=1), ap.max(axis=1)
        mid = 0.5 * (lo + hi)
        off = problem.coef_star[0] - mid
        width = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    mid_side = np.where(np.abs(off) <= 1e-9 * np.maximum(1.0, width), default, -np.sign(off))
    if not tight:
        return mid_side
    rows = np.arange(n)
    j = np.argmax(np.where(problem.active, problem.half_width, -1.0), axis=1)
    e = problem.lateral0[rows, j] + problem.lateral1[rows, j] @ alpha_r
    tie = np.abs(e) <= 1e-6 * np.maximum(1e-3, problem.half_width[rows, j])
    return np.where(tie, mid_side, np.sign(e))


def _dual_bound(comp: MultiCompiled) -> float | None:
    lam = comp.relax_cons[2].dual_value
    mu = comp.relax_cons[3].dual_value
    if lam is None or mu is None:
        return None
    lam = np.maximum(np.asarray(lam, dtype=float).ravel(), 0.0)
    mu = np.maximum(np.asarray(mu, dtype=float).ravel(), 0.0)
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(mu))):
        return None
    p = comp.p
    kt = float(np.asarray(comp.kt.value))
    m_mat = kt * np.eye(p) - (lam @ comp.g2.value).reshape(p, p, order="F")
    m_mat = 0.5 * (m_mat + m_mat.T)
    if np.min(np.linalg.eigvalsh(m_mat)) <= 0.0:
        return None
    b = -(lam @ comp.g1.value) + mu @ comp.ha.value
    bound = -0.25 * float(b @ np.linalg.solve(m_mat, b)) - float(lam @ comp.g0.value)
    bound -= float(mu @ comp.hb.value)
    return bound if math.isfinite(bound) else None


def solve_multi(
    solver: Any, problem: TrajectoryProblem, opts: Mapping[str, Any]
) -> SolverResult:
    """The ``socp`` answer for a ``p > 1`` problem (see the module docstring)."""
    prefer = opts["prefer"] or "low"
    settings = {"max_iter": int(opts["max_iter"])}
    rtol = float(opts["feasibility_rtol"])
    p = problem.free_coefficients
    t0 = time.perf_counter()
    n_obs, n_samp, n_steer = problem.shape
    key = (problem.shape, p)
    build_time = 0.0
    comp = solver._multi_cache.get(key)
    if comp is None:
        comp = MultiCompiled(n_obs * n_samp, 2 * n_steer, n_steer, p)
        solver._multi_cache[key] = comp
        build_time = time.perf_counter() - t0
    t1 = time.perf_counter()
    deadline = math.inf if opts["time_limit"] is None else t1 + float(opts["time_limit"])
    c, t_mat = _frame(problem)
    j_min = problem.objective(c)
    j_unit = max(1.0, abs(j_min))
    sigma2 = float(t_mat[:, 0] @ np.asarray(problem.q_matrix) @ t_mat[:, 0])
    kappa = sigma2 / j_unit
    iterations = 0
    details: dict[str, Any] = {
        "relaxation_status": "not run",
        "proven": True,
        "lower_bound_proven": False,
        "variable": {"center": c.tolist(), "transform": t_mat.tolist()},
        "formulation": f"lifted PSD relaxation, p = {p}",
    }

    def finish(status, alpha, message, lower=None):
        return make_result(
            problem,
            solver.name,
            status,
            alpha,
            lower_bound=lower,
            solve_time_s=time.perf_counter() - t1,
            build_time_s=build_time,
            iterations=iterations,
            message=message,
            details=details,
        )

    d0 = problem.lateral1
    stuck = np.all(d0 == 0.0, axis=-1) & problem.active & (problem.g0 < 0.0)
    if stuck.any():
        i = int(np.argwhere(stuck)[0, 0])
        return finish(
            SolverStatus.INFEASIBLE,
            None,
            f"obstacle {i} violates an alpha-independent clearance sample (it covers the "
            "leg's start or goal): proof",
        )

    # ---- (a) relaxation
    comp.kt.value = kappa
    comp.g2.value, comp.g1.value, comp.g0.value = _relax_rows(problem, c, t_mat)
    comp.ha.value, comp.hb.value = _heading_rows(problem, c, t_mat)
    r_status, r_native, it = clarabel_solve(comp.relax, settings, deadline)
    iterations += it
    details["relaxation_status"] = r_native
    if r_native == "infeasible":
        return finish(SolverStatus.INFEASIBLE, None, "relaxation: infeasible (proof)")
    lower: float | None = None
    alpha_r, tight = c, False
    yv, ym = comp.yvec.value, comp.ymat.value
    if r_status in (SolverStatus.OPTIMAL, SolverStatus.INACCURATE) and yv is not None:
        y_r = np.asarray(yv, dtype=float).ravel()
        if np.all(np.isfinite(y_r)) and ym is not None:
            alpha_r = c + t_mat @ y_r
            gap_mat = np.asarray(ym, dtype=float) - np.outer(y_r, y_r)
            tight = float(np.max(np.abs(gap_mat))) <= 1e-6 * max(1.0, float(np.trace(ym)))
            details["relaxation_alpha"] = alpha_r.tolist()
            details["relaxation_tight"] = tight
            dual = _dual_bound(comp) if r_status is SolverStatus.OPTIMAL else None
            if dual is not None:
                lower = max(j_min, j_min + j_unit * dual)
                details["lower_bound_proven"] = True

    # ---- (b) restriction
    sides = _sides(problem, alpha_r, tight, prefer)
    lin_points = [(alpha_r, "tangent at relaxation alpha")]
    if opts["warm_alpha"] is not None:
        lin_points.insert(
            0, (problem.coefficient_vector(opts["warm_alpha"]), "tangent at warm start")
        )
    lin_points.append((c, "tangent at coef_star"))
    attempts = [(sides, a, f"relaxation sides, {label}") for a, label in lin_points]
    n_primary = len(attempts)
    if opts["flip_sides"]:
        for i in range(n_obs):
            if problem.window_active[i]:
                flipped = sides.copy()
                flipped[i] = -flipped[i]
                attempts.append((flipped, alpha_r, f"side of obstacle {i} flipped"))

    def restrict(sd, a_lin, extra=None):
        a_c, b_c = _side_rows(problem, c, t_mat, sd)
        if n_steer:
            a_s, b_s = _steer_rows(problem, c, t_mat, a_lin)
        else:
            a_s, b_s = np.empty((0, p)), np.empty(0)
        a_h, b_h = _heading_rows(problem, c, t_mat)
        blocks_a, blocks_b = [a_c, a_s, a_h], [b_c, b_s, b_h]
        if extra is None:
            qp, prob = comp, comp.restrict
        else:  # rate + trust-region rows on alpha: (A T) y <= b - A c
            a_x, b_x = normalise(extra[0] @ t_mat, extra[1] - extra[0] @ c)
            blocks_a.append(a_x)
            blocks_b.append(b_x)
            n_rows = sum(len(b) for b in blocks_b)
            qp = solver._vector_qp(n_rows, p)
            prob = qp.problem
        qp.kt.value = kappa
        qp.ra.value = np.concatenate(blocks_a)
        qp.rb.value = np.concatenate(blocks_b)
        status, native, its = clarabel_solve(prob, settings, deadline)
        y = qp.y.value
        if status not in (SolverStatus.OPTIMAL, SolverStatus.INACCURATE) or y is None:
            return status, native, None, its
        alpha = c + t_mat @ np.asarray(y, dtype=float).ravel()
        if not np.all(np.isfinite(alpha)):
            return SolverStatus.ERROR, native, None, its
        return status, native, alpha, its

    best: tuple[float, FloatArray, str] | None = None
    best_alpha = c
    tried: list[dict[str, Any]] = []
    failure: tuple[SolverStatus, Any, str] | None = None
    for k_try, (sd, a_lin, label) in enumerate(attempts):
        status, native, alpha, its = restrict(sd, a_lin)
        iterations += its
        ok = alpha is not None and problem.is_sample_feasible(alpha, rtol=rtol, rate=False)
        tried.append({"attempt": label, "status": native, "checked": bool(ok)})
        if ok:
            obj = problem.objective(alpha)
            if best is None or obj < best[0]:
                best, best_alpha = (obj, sd, label), alpha
            if k_try < n_primary:
                break
        elif status is not SolverStatus.INFEASIBLE and failure is None:
            failure = (
                SolverStatus.INACCURATE if alpha is not None else status,
                alpha,
                f"{label}: {native}",
            )
        if status is SolverStatus.LIMIT:
            break
    details["attempts"] = tried
    if best is None:
        details["proven"] = False
        if failure is None:
            return finish(
                SolverStatus.INFEASIBLE,
                None,
                "restriction infeasible for every side choice tried (not a proof)",
                lower,
            )
        return finish(failure[0], failure[1], f"restriction: {failure[2]}", lower)
    obj, sd, label = best
    for _ in range(CCP_STEPS):
        if not (
            n_steer and np.any(problem.steering_values(best_alpha) > -1e-6 * problem.steer_bound)
        ):
            break
        status, _, alpha2, its = restrict(sd, best_alpha)
        iterations += its
        if alpha2 is None or not problem.is_sample_feasible(alpha2, rtol=rtol, rate=False):
            break
        obj2 = problem.objective(alpha2)
        if not obj2 < obj - 1e-12 * max(1.0, abs(obj)):
            break
        best_alpha, obj = alpha2, obj2
        label += " + re-linearised"
    if problem.n_rate and not problem.is_sample_feasible(best_alpha, rtol=rtol):

        def with_rows(a_rows, b_rows, a_lin):
            nonlocal iterations
            _, _, alpha, its = restrict(sd, a_lin, (a_rows, b_rows))
            iterations += its
            return alpha

        width = np.abs(t_mat) @ np.full(p, 0.25)
        # from the answer, then coef_star and the warm start (a tracking objective's
        # minimiser is the plan being driven, which met the rate)
        starts = [best_alpha, c]
        if opts["warm_alpha"] is not None:
            starts.append(problem.coefficient_vector(opts["warm_alpha"]))
        found, trials = sequential_rate(problem, with_rows, np.array(starts), width, rtol=rtol)
        details["rate_trials"] = trials
        if found is None:
            return rate_not_met(finish, details, sd, lower)
        best_alpha, obj = found, problem.objective(found)
        label += " + steering rate (trust region)"
    return close_restriction(
        finish,
        details,
        sides=sd,
        label=label,
        alpha=best_alpha,
        objective=obj,
        lower=lower,
        relaxation_status=r_native,
    )
